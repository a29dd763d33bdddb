#!/usr/bin/env bash
# One call on a GPU machine: unpack an archive made by pack-gpu-tests.sh and run the parts
# asked for, logging under $OUT (default /tmp/rbf-out):
#   tests     every GPU test, then again under compute-sanitizer memcheck and racecheck
#   sass      disassemble the ray-cast and sampler kernels: global load widths per kernel
#   bench     CudaBenchmark with the remaining arguments (after "bench")
#   alttests  the GPU tests (no sanitizer) against each alternative library lib-alt*/
#   ncu       Nsight Compute metrics of the target frame (memory traffic, occupancy)
# Extra benchmark arguments of ncu come from $NCU_ARGS.
#   Testing/GPU/device-check.sh ARCHIVE.tar.xz tests sass bench --head h.rbf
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
           END { for (k in n) print n[k], k }' "$W/sass.txt" | sort -k2 | grep -E "RayFunctor|SampleFunctor" | sed -E 's/ _Z.*(RayFunctor|SampleFunctor).*EvT_ii/ \1/'
      xz -c "$W/sass.txt" > "$OUT/sass.txt.xz"
      for alt in "$P"/lib-alt*; do
        [ -d "$alt" ] || continue
        a=$(basename "$alt")
        cuobjdump -sass "$alt/libRBFVolumeCore.so.1" > "$W/sass-$a.txt" 2>&1
        echo "--- $a: loads of the per-pixel ray kernel (RayFunctor) ---"
        awk '/Function :/ { f = $3 } /(LDG|LD\.E|LDL)/ { match($0, /(LDG|LD|LDL)[.A-Z0-9]*/); n[f " " substr($0, RSTART, RLENGTH)]++ }
             END { for (k in n) print n[k], k }' "$W/sass-$a.txt" | grep "RayFunctor" | sed 's/ _Z.*EvT_ii//' 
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
