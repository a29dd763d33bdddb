#!/bin/bash
# One device call's worth of GPU work, in parts. Lay out a folder with rbf-gpu.tar.xz
# (Testing/GPU/pack-gpu-tests.sh BUILD DIR/rbf-gpu.tar.xz [ALT_BUILD], e.g. ALT_BUILD with
# -DRBF_CUDA_FAST_MATH=ON -DRBF_CUDA_FAST_EXP=ON), head256.rbf (Docs/CUDA.md, "Reproducing")
# scenes.tar.xz (optional: recorded mapper frames, Docs/SceneReplay.md, replayed by
# gpuTestCudaReplay: all of them in "quick", the first 12 under the sanitizers); copy this
# script there as go.sh and run on the GPU machine, e.g.:  bash go.sh quick head synth
#   quick     the GPU tests (no sanitizer)           sanitize  the GPU tests + compute-sanitizer
#   alttests  the GPU tests with each lib-alt*/           head      UNC head 1024^2: grid on/off, alt1
#   synth     the ~16M-RBF octree 1024^2: grid on/off, alt1   cpu  CUDA vs the CPU backend
#   ncu       Nsight Compute on the head's and the synthetic tree's 1024^2 4-sample frame
#   sass      global load widths of the ray-cast kernel in lib/ and lib-alt1/ (cuobjdump)
#   ab        lib/ and every lib-alt*/ alternating, 3 rounds, the 1024^2 4/8-sample frames
#   ncuwf     Nsight Compute summary per wavefront kernel (march, shade, composite), head 1024^2
# grep --line-buffered: a call cut off at its time limit still returns what ran (the tee to
# $OUT gets each line as it comes, not a block held in a pipe).
cd "$(dirname "$0")"
mkdir -p x && tar xf rbf-gpu.tar.xz -C x
P=$PWD/x/rbf-gpu
if [ -f scenes.tar.xz ]; then
  mkdir -p sc && tar xJf scenes.tar.xz -C sc && S=$(ls -d sc/*/ | head -1) && S=$PWD/${S%/}
  mkdir -p sc12 && ls "$S"/*.rbfscene | head -12 | xargs -r cp -t sc12 && S12=$PWD/sc12
fi
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv
F="blend [0-9] LOD|skip grid|tail bounds|device:|read |synthesised|CPU backend|error|failed"
T="PASS|SKIP|FAIL|CLEAN|DIRTY|scenes:|recorded scenes|vs CPU evaluate|wavefront|differs|ERROR|CHECK"
bench() { # bench LIBDIR SECONDS ARGS...
  local lib=$1 s=$2; shift 2
  [ -d "$lib" ] || { echo "(no $lib: skipped)"; return; }
  LD_LIBRARY_PATH=$lib:$P/lib timeout "$s" "$P/bin/CudaBenchmark" "$@" 2>&1 | grep --line-buffered -E "$F"
}
for part in "$@"; do case $part in
quick) echo "=== quick tests $(date +%T)"; RBF_SCENE_DIR=${S:-} LD_LIBRARY_PATH=$P/lib timeout 200 "$P/run-gpu-tests.sh" 2>&1 | grep --line-buffered -E "$T" ;;
sanitize) echo "=== tests + sanitizers $(date +%T)"; RBF_SCENE_DIR=${S12:-} LD_LIBRARY_PATH=$P/lib timeout 280 "$P/run-gpu-tests.sh" --sanitize 2>&1 | grep --line-buffered -E "$T" ;;
alttests) for alt in "$P"/lib-alt*; do [ -d "$alt" ] || continue
    echo "=== tests with $(basename "$alt") ($(grep "$(basename "$alt"):" "$P/ALTERNATIVES")) $(date +%T)"
    RBF_SCENE_DIR=${S:-} timeout 200 "$P/run-gpu-tests.sh" --lib "$alt" 2>&1 | grep --line-buffered -E "$T"
  done ;;
head) A="--head head256.rbf --no-synth --sizes 1024 --blends 4,8 --lods 0,1 --cpu none --reps 5"
  for r in "$P/lib:" "$P/lib:--no-grid" "$P/lib-alt1:"; do echo "=== head ${r#*:} ${r%%:*} $(date +%T)"; bench "${r%%:*}" 60 $A ${r#*:}; done ;;
synth) A="--synth-cache /tmp/synth.rbf --sizes 1024 --blends 4,8 --lods 0,1 --cpu none --reps 5"
  for r in "$P/lib:" "$P/lib:--no-grid" "$P/lib-alt1:"; do echo "=== synth ${r#*:} ${r%%:*} $(date +%T)"; bench "${r%%:*}" 150 $A ${r#*:}; done ;;
cpu) echo "=== CUDA vs CPU $(date +%T)"; bench "$P/lib" 240 --head head256.rbf --synth-cache /tmp/synth.rbf --sizes 512,1024 --blends 1,4,8 --lods 0,1 --cpu targets --reps 5 ;;
ncu) M=gpu__time_duration.sum,smsp__inst_executed.sum,smsp__thread_inst_executed_per_inst_executed.ratio
  M=$M,smsp__issue_active.avg.pct_of_peak_sustained_active,sm__warps_active.avg.pct_of_peak_sustained_active
  M=$M,sm__throughput.avg.pct_of_peak_sustained_elapsed,launch__registers_per_thread,launch__block_size
  M=$M,l1tex__t_bytes.sum,lts__t_bytes.sum,dram__bytes_read.sum,dram__bytes_write.sum
  M=$M,l1tex__t_sector_hit_rate.pct,lts__t_sector_hit_rate.pct
  M=$M,l1tex__t_bytes_pipe_lsu_mem_local_op_ld.sum,l1tex__t_bytes_pipe_lsu_mem_local_op_st.sum
  for s in "head:--head head256.rbf --no-synth" "synth:--synth-cache /tmp/synth.rbf"; do
    echo "=== ncu ${s%%:*} $(date +%T)"
    LD_LIBRARY_PATH=$P/lib timeout 200 ncu --clock-control none --kernel-name regex:forEach2D \
      --launch-skip 2 --launch-count 1 --metrics $M --section WarpStateStats \
      "$P/bin/CudaBenchmark" --cpu none --sizes 1024 --blends 4 --lods 0 --reps 1 ${s#*:} 2>&1 |
      grep --line-buffered -E "forEach2D|__|Stall|stall|Warp Cycles|blend [0-9] LOD|==ERR|==WARN" | cut -c1-150
  done ;;
sass) for l in lib lib-alt1; do [ -f "$P/$l/libRBFVolumeCore.so.1" ] || continue; echo "=== sass $l"
    # LD.E generic, LDG global, LDL/STL local (stack); .128 = 16-byte loads. The default kernel.
    cuobjdump -sass "$P/$l/libRBFVolumeCore.so.1" 2>&1 | awk '/Function :/ { f = $3 }
      /(LDG|LD\.E|LDL|STL)/ { match($0, /(LDG|LD|LDL|STL)[.A-Z0-9]*/); n[f " " substr($0, RSTART, RLENGTH)]++ }
      END { for (k in n) print n[k], k }' | grep "RayFunctor" | sed -E 's/ _Z.*EvT_ii//' | sort -k2
  done ;;
ab) A="--head head256.rbf --synth-cache /tmp/synth.rbf --sizes 1024 --blends 4,8 --lods 0,1 --cpu none --reps 5"
  for round in 1 2 3; do for l in "$P"/lib "$P"/lib-alt*; do [ -d "$l" ] || continue
    echo "=== ab $(basename "$l") round $round $(date +%T)"; bench "$l" 100 $A; done; done ;;
ncuwf) M=gpu__time_duration.sum,smsp__thread_inst_executed_per_inst_executed.ratio
  M=$M,sm__warps_active.avg.pct_of_peak_sustained_active,smsp__issue_active.avg.pct_of_peak_sustained_active
  M=$M,launch__registers_per_thread,dram__bytes_read.sum,dram__bytes_write.sum
  M=$M,l1tex__t_bytes_pipe_lsu_mem_local_op_ld.sum,l1tex__t_bytes_pipe_lsu_mem_local_op_st.sum
  echo "=== ncu wavefront head $(date +%T)"
  LD_LIBRARY_PATH=$P/lib timeout 200 ncu --clock-control none --kernel-name regex:forEach1D \
    --launch-count 400 --metrics $M --print-summary per-kernel \
    "$P/bin/CudaBenchmark" --cpu none --sizes 1024 --blends 4 --lods 0 --reps 1 --head head256.rbf \
    --no-synth 2>&1 | grep --line-buffered -E "forEach1D|__|blend [0-9] LOD|==ERR|==WARN" |
    sed -e 's/rbf::cudadetail:://g' | cut -c1-160 ;;
esac; done
echo "=== end $(date +%T)"
