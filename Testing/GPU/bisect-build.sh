#!/bin/bash
# Builds rbfcore (CUDA, no VTK) and CudaBenchmark of each commit of the 16M-frame bisect
# (session 6 note) in worktrees under /work/bis, then: pack as in Testing/GPU/gpu-go.sh
# expects (bis.tar.xz: b-<commit>/{bin,lib}, common/ with libcudart and libgomp, bis.sh).
set -x
cd "$(dirname "$0")/../.."
for c in 32b6e6e 472db83 586966e 2849205; do
  wt=/work/bis/wt-$c; b=/work/bis/b-$c
  [ -d $wt ] || git worktree add --detach $wt $c
  cmake -S $wt -B $b -DCMAKE_BUILD_TYPE=Release -DRBF_BUILD_VTK=OFF -DRBF_ENABLE_CUDA=ON >/dev/null
  make -C $b -j2 rbfcore 2>&1 | tail -2
  g++ -O3 -DNDEBUG -fopenmp -DRBF_HAVE_CUDA -I $wt/Core/include -I $b/Core/include $wt/Benchmarks/CudaBenchmark.cxx -L$b/lib -lRBFVolumeCore -Wl,-rpath,'$ORIGIN/../lib' -o $b/bin/CudaBenchmark && echo BUILT $c
  date
done
