#!/usr/bin/env bash
# Run every packed GPU test (see pack-gpu-tests.sh); with --sanitize also under
# compute-sanitizer's memcheck and racecheck; with --lib DIR the tests load DIR's libraries
# before the packed lib/ (e.g. an alternative build, lib-alt1/). Exit status: 0 when every
# test passed or skipped and every sanitizer run was clean.
HERE=$(cd "$(dirname "$0")" && pwd)
sanitize=0
first=
while [ $# -gt 0 ]; do
  case $1 in
    --sanitize) sanitize=1 ;;
    --lib) [ -d "${2:-}" ] || { echo "$0: --lib needs a folder" >&2; exit 2; }; first=$(cd "$2" && pwd); shift ;;
    *) echo "usage: $0 [--sanitize] [--lib DIR]" >&2; exit 2 ;;
  esac
  shift
done
export LD_LIBRARY_PATH="${first:+$first:}$HERE/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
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
