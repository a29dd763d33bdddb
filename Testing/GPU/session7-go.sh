#!/bin/bash
# Session 7 GPU call (not run: no device). Lay out a folder with rbf-gpu.tar.xz
# (Testing/GPU/pack-gpu-tests.sh BUILD DIR/rbf-gpu.tar.xz), head256.rbf (Docs/CUDA.md,
# "Reproducing") and, for "bis", bis.tar.xz (Testing/GPU/bisect-build.sh), copy this script
# there as go.sh and run on the GPU machine: bash go.sh tests bench bis   (or: quick)
cd "$(dirname "$0")"
mkdir -p x && tar xf rbf-gpu.tar.xz -C x
P=$PWD/x/rbf-gpu
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv
for part in "$@"; do case $part in
tests) echo "=== tests $(date +%T)"; LD_LIBRARY_PATH=$P/lib timeout 260 $P/run-gpu-tests.sh --sanitize 2>&1 | grep -E "PASS|SKIP|FAIL|CLEAN|DIRTY|scenes:|vs CPU evaluate|ERROR|CHECK" ;;
bench) A="--head head256.rbf --synth-cache /tmp/synth.rbf --sizes 1024 --blends 4,8 --lods 0,1 --cpu none --reps 5"
  for g in "" --no-grid; do echo "=== bench $g $(date +%T)"; LD_LIBRARY_PATH=$P/lib timeout 170 $P/bin/CudaBenchmark $A $g 2>&1 | grep -E "blend [0-9] LOD|skip grid|tail bounds|device:|read |synthesised"; done ;;
bis) mkdir -p y && tar xJf bis.tar.xz -C y && cd y && export LD_LIBRARY_PATH=$PWD/common
  B="--head ../head256.rbf --no-synth --sizes 1024 --blends 4,8 --lods 0 --cpu none --reps 5"
  for r in "2849205 --no-tails" "32b6e6e" "472db83" "586966e --no-tails" "586966e" "2849205" "32b6e6e" "2849205 --no-tails"; do set -- $r; echo "=== bis $r $(date +%T)"; timeout 60 b-$1/bin/CudaBenchmark $B $2 2>&1 | grep -E "blend [0-9] LOD"; done; cd .. ;;
quick) echo "=== quick tests $(date +%T)"; LD_LIBRARY_PATH=$P/lib timeout 100 $P/run-gpu-tests.sh 2>&1 | grep -E "PASS|SKIP|FAIL|scenes:|vs CPU evaluate|ERROR|CHECK"
  for g in "" --no-grid "" --no-grid; do echo "=== head $g $(date +%T)"; LD_LIBRARY_PATH=$P/lib timeout 60 $P/bin/CudaBenchmark --head head256.rbf --no-synth --sizes 1024 --blends 4,8 --lods 0,1 --cpu none --reps 5 $g 2>&1 | grep -E "blend [0-9] LOD|skip grid|device:"; done ;;
esac; done
echo "=== end $(date +%T)"
