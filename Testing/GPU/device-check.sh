#!/usr/bin/env bash
# One call on a GPU machine: unpack an archive made by pack-gpu-tests.sh and run the parts
# asked for, logging under $OUT (default /tmp/rbf-out):
#   tests     every GPU test, then again under compute-sanitizer memcheck and racecheck
#   sass      disassemble the ray-cast and sampler kernels: global load widths per kernel
#   bench     CudaBenchmark with the remaining arguments (after "bench")
#   alttests  the GPU tests (no sanitizer) against each alternative library lib-alt*/
#   variants  CudaBenchmark on the target configurations for each kernel variant
#             (RBF_CUDA_KERNEL) of the main library and of each lib-alt*/
#   ncu       Nsight Compute metrics of the target frame (memory traffic, occupancy)
# Extra benchmark arguments of variants/ncu come from $VARIANT_ARGS / $NCU_ARGS.
#   Testing/GPU/device-check.sh ARCHIVE.tar.xz tests sass variants bench --head h.rbf
set -u
ARCHIVE=$1
shift
OUT=${OUT:-/tmp/rbf-out}
mkdir -p "$OUT"
W=$(mktemp -d)
tar -C "$W" -xf "$ARCHIVE" || exit 1
P=$W/rbf-gpu
export LD_LIBRARY_PATH="$P/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.sm,clocks.max.sm,temperature.gpu --format=csv
echo "archive $(cat "$P/VERSION"), $(nproc) cores"
status=0
while [ $# -gt 0 ]; do
  part=$1
  shift
  case $part in
    tests)
      echo "=== tests (+ compute-sanitizer) ==="
      "$P/run-gpu-tests.sh" --sanitize 2>&1 | tee "$OUT/tests.log" | grep -E "PASS|SKIP|FAIL|CLEAN|DIRTY|scenes:|vs CPU evaluate|kernel|ERROR" || true
      [ "${PIPESTATUS[0]}" -eq 0 ] || status=1
      ;;
    sass)
      echo "=== SASS: global loads per kernel ==="
      cuobjdump -sass "$P/lib/libRBFVolumeCore.so.1" > "$W/sass.txt" 2>&1
      # LD.E = generic loads (the compiler could not prove the address global), LDG = global,
      # LDL/STL = local memory (stack), .128 = 16-byte accesses.
      awk '/Function :/ { f = $3 } /(LDG|LD\.E|LDL|STL)/ { match($0, /(LDG|LD|LDL|STL)[.A-Z0-9]*/); n[f " " substr($0, RSTART, RLENGTH)]++ }
           END { for (k in n) print n[k], k }' "$W/sass.txt" | sort -k2 | grep -E "RayFunctorILi(0|4)ELb0|SampleFunctor" | sed -E 's/ _Z.*(RayFunctorILi[0-9]ELb[01]|SampleFunctor).*EvT_ii/ \1/'
      xz -c "$W/sass.txt" > "$OUT/sass.txt.xz"
      for alt in "$P"/lib-alt*; do
        [ -d "$alt" ] || continue
        a=$(basename "$alt")
        cuobjdump -sass "$alt/libRBFVolumeCore.so.1" > "$W/sass-$a.txt" 2>&1
        echo "--- $a: loads of the default ray kernel (RayFunctor<4, false>) ---"
        awk '/Function :/ { f = $3 } /(LDG|LD\.E|LDL)/ { match($0, /(LDG|LD|LDL)[.A-Z0-9]*/); n[f " " substr($0, RSTART, RLENGTH)]++ }
             END { for (k in n) print n[k], k }' "$W/sass-$a.txt" | grep "RayFunctorILi4ELb0" | sed 's/ _Z.*EvT_ii//' 
      done
      ;;
    alttests)
      for alt in "$P"/lib-alt*; do
        [ -d "$alt" ] || continue
        echo "=== tests with $(basename "$alt") ($(grep "$(basename "$alt"):" "$P/ALTERNATIVES" 2>/dev/null)) ==="
        for t in "$P"/bin/gpuTest*; do
          LD_LIBRARY_PATH="$alt:$P/lib" "$t" > "$W/alt.log" 2>&1
          echo "exit $? $(basename "$t"): $(grep -E "scenes:|vs CPU evaluate|CHECK failed" "$W/alt.log" | head -5 | tr '\n' ' ')"
        done
      done
      ;;
    variants)
      # Each variant times the target frames; the fastest (sum of the target frames' kernel
      # times) is exported as RBF_CUDA_KERNEL for the parts after this one.
      echo "=== kernel variants (target frames; RBF_CUDA_KERNEL, library) ==="
      best=""
      bestms=1e30
      for lib in lib $(cd "$P" && ls -d lib-alt* 2>/dev/null); do
        [ -d "$P/$lib" ] || continue
        if [ $lib = lib ]; then vs=${MAIN_VARIANTS:-"g0 g4 g5 g6 c0 c4 c5"}; else vs=${ALT_VARIANTS:-"g4 c4"}; fi
        for v in $vs; do
          LD_LIBRARY_PATH="$P/$lib:$P/lib" RBF_CUDA_KERNEL=$v "$P/bin/CudaBenchmark" --cpu none --sizes 1024 \
            --blends 4 --lods 0 --reps 5 ${VARIANT_ARGS:-} > "$W/variant.log" 2>&1 || status=1
          lines=$(grep -E "^\| [Us]" "$W/variant.log" | grep "1024^2")
          sum=$(echo "$lines" | awk -F'|' '{ s += $6 } END { print s }')
          echo "$lines" | awk -F'|' -v v="$v" -v l="$lib" '{ printf "%-8s %-4s %-24s kernel %8s ms  regs %s  occupancy %s\n", l, v, $2, $6, $12, $14 }'
          if [ $lib = lib ] && awk -v a="$sum" -v b="$bestms" 'BEGIN { exit !(a < b) }'; then
            best=$v
            bestms=$sum
          fi
        done
      done
      if [ -n "$best" ]; then
        export RBF_CUDA_KERNEL=$best
        echo "fastest variant of lib: $best (sum of target kernels $bestms ms); used from here on"
      fi
      ;;
    ncu)
      echo "=== ncu ==="
      ncu --clock-control none --kernel-name regex:forEach2D --launch-skip 2 --launch-count 1 \
        --metrics dram__bytes_read.sum,dram__bytes_write.sum,lts__t_bytes.sum,l1tex__t_bytes.sum,sm__warps_active.avg.pct_of_peak_sustained_active,sm__throughput.avg.pct_of_peak_sustained_elapsed,gpu__time_duration.sum,smsp__inst_executed.sum,l1tex__t_sector_hit_rate.pct,lts__t_sector_hit_rate.pct \
        "$P/bin/CudaBenchmark" --cpu none --sizes 1024 --blends 4 --lods 0 --reps 1 ${NCU_ARGS:-} > "$OUT/ncu.log" 2>&1
      grep -E "forEach2D|dram__|lts__|l1tex__|sm__|gpu__time|smsp__|lattice|^\|" "$OUT/ncu.log" | cut -c1-160
      ;;
    bench)
      echo "=== benchmark ==="
      "$P/bin/CudaBenchmark" --csv "$OUT/bench.csv" "$@" 2>&1 | tee "$OUT/bench.log"
      [ "${PIPESTATUS[0]}" -eq 0 ] || status=1
      break
      ;;
    *)
      echo "unknown part $part" >&2
      status=2
      ;;
  esac
done
exit $status
