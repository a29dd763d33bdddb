#!/usr/bin/env bash
# Pack the built GPU test and benchmark programs with the shared libraries they need into one
# self-contained archive for a GPU machine that has a driver but no VTK or project SDK
# (e.g. Ubuntu 24.04 with CUDA 13: binaries built on Debian 12 run there with their libraries
# beside them; see Docs/CUDA.md).
#
#   Testing/GPU/pack-gpu-tests.sh BUILD_DIR OUT.tar.xz [ALT_BUILD_DIR...]
#
# ALT_BUILD_DIR (optional, any number): other builds of rbfcore (e.g. with a changed header
# or compiler flags) whose libraries go to lib-alt1/, lib-alt2/, ..., so device-check.sh can
# test and time them against the main one in the same call.
#
# On the GPU machine:
#   tar xf OUT.tar.xz && rbf-gpu/run-gpu-tests.sh            # the tests
#   rbf-gpu/run-gpu-tests.sh --sanitize                      # + compute-sanitizer memcheck/racecheck
#   rbf-gpu/run-gpu-tests.sh --lib rbf-gpu/lib-alt1          # the tests with an ALT_BUILD library
#   rbf-gpu/run.sh CudaBenchmark [args]                       # any packed program
#
# Left out on purpose: the C library and loader (the target's newer glibc serves), libcuda
# (it belongs to the target's driver), libstdc++/libgcc_s (the target's are newer and
# backward compatible; shipping ours would shadow them for tools such as compute-sanitizer).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 BUILD_DIR OUT.tar.xz [ALT_BUILD_DIR...]" >&2
  exit 2
fi
BUILD=$(cd "$1" && pwd)
OUT=$2
case "$OUT" in /*) ;; *) OUT="$PWD/$OUT" ;; esac
HERE=$(cd "$(dirname "$0")" && pwd)
STAGE=$(mktemp -d)
trap 'rm -rf "$STAGE"' EXIT
PKG="$STAGE/rbf-gpu"
mkdir -p "$PKG/bin" "$PKG/lib"

shopt -s nullglob
progs=("$BUILD"/bin/gpuTest* "$BUILD"/bin/*CudaBenchmark*)
if [ ${#progs[@]} -eq 0 ]; then
  echo "$0: no GPU programs in $BUILD/bin (build the gpu-tests target with RBF_ENABLE_CUDA=ON)" >&2
  exit 1
fi
for p in "${progs[@]}"; do
  cp -p "$p" "$PKG/bin/"
done

skip='^(linux-vdso|ld-linux|libc\.so|libm\.so|libdl\.so|libpthread\.so|librt\.so|libcuda\.so|libstdc\+\+\.so|libgcc_s\.so)'
missing=0
for p in "${progs[@]}"; do
  # "name => path (addr)" lines; "not found" means the program would not start here either.
  while read -r name arrow path _; do
    [ "$arrow" = "=>" ] || continue
    if [ "$path" = "not" ]; then
      echo "$0: $p needs $name, which ldd cannot find" >&2
      missing=1
      continue
    fi
    if [[ $name =~ $skip ]]; then
      continue
    fi
    cp -pL "$path" "$PKG/lib/$name"
  done < <(LD_LIBRARY_PATH="$BUILD/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ldd "$p")
done
[ $missing -eq 0 ] || exit 1

n=0
for alt in "${@:3}"; do
  n=$((n + 1))
  mkdir -p "$PKG/lib-alt$n"
  cp -pL "$alt/lib/libRBFVolumeCore.so.1" "$PKG/lib-alt$n/"
  echo "lib-alt$n: $alt" >> "$PKG/ALTERNATIVES"
done

cat > "$PKG/run.sh" <<'RUN'
#!/usr/bin/env bash
# Run one packed program with the packed libraries: run.sh PROGRAM [args...]
HERE=$(cd "$(dirname "$0")" && pwd)
prog=$1
shift
export LD_LIBRARY_PATH="$HERE/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
exec "$HERE/bin/$prog" "$@"
RUN
cp "$HERE/run-gpu-tests.sh" "$HERE/device-check.sh" "$PKG/"
chmod +x "$PKG/run.sh" "$PKG/run-gpu-tests.sh" "$PKG/device-check.sh"
( cd "$BUILD" && git -C "$HERE" rev-parse --short HEAD 2>/dev/null || echo unknown ) > "$PKG/VERSION"

tar -C "$STAGE" -cJf "$OUT.tmp" rbf-gpu
mv "$OUT.tmp" "$OUT"
echo "packed ${#progs[@]} programs and $(ls "$PKG/lib" | wc -l) libraries into $OUT ($(du -h "$OUT" | cut -f1))"
