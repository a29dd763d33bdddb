#!/usr/bin/env bash
# Run every packed GPU test (see pack-gpu-tests.sh); with --sanitize also under
# compute-sanitizer's memcheck and racecheck. Exit status: 0 when every test passed or
# skipped and every sanitizer run was clean.
HERE=$(cd "$(dirname "$0")" && pwd)
export LD_LIBRARY_PATH="$HERE/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
sanitize=0
[ "${1:-}" = "--sanitize" ] && sanitize=1
fail=0
summary=()
for t in "$HERE"/bin/gpuTest*; do
  n=$(basename "$t")
  "$t"
  rc=$?
  case $rc in
    0) summary+=("PASS  $n") ;;
    77) summary+=("SKIP  $n") ;;
    *) summary+=("FAIL  $n (exit $rc)"); fail=1 ;;
  esac
  if [ $sanitize -eq 1 ] && [ $rc -eq 0 ]; then
    for tool in memcheck racecheck; do
      extra=()
      [ $tool = memcheck ] && extra=(--leak-check full)
      if compute-sanitizer --tool $tool "${extra[@]}" --error-exitcode 99 "$t" > "/tmp/$n.$tool.log" 2>&1; then
        summary+=("CLEAN $n $tool: $(grep -E 'ERROR SUMMARY|RACECHECK SUMMARY' "/tmp/$n.$tool.log" | tail -1)")
      else
        summary+=("DIRTY $n $tool (see below)"); fail=1
        tail -40 "/tmp/$n.$tool.log"
      fi
    done
  fi
done
printf '%s\n' "${summary[@]}"
exit $fail
