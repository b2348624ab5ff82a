#!/usr/bin/env bash
# run.sh BUILD_DIR SECONDS [HARNESS...]: runs each libFuzzer harness (all of them by default) for
# SECONDS seconds, one after the other on one core, and prints a table of what each did.
#
# Each harness starts from its seed corpus (tests/fuzz/corpus/NAME, never written to) and keeps
# what it learns in BUILD_DIR/corpus/NAME, so a later run goes on from there. A crash, a broken
# invariant, an input slower than 10 s (a hang) or one using more than 2 GiB is saved under
# BUILD_DIR/artifacts/NAME/ and makes the run fail; turn it into a regression test (see
# docs/reliability.md), then delete the artifact.
set -u
build=$1
seconds=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
if [ $# -gt 0 ]; then
  harnesses=("$@")
else
  harnesses=(packets notation au_library rig openface script settings expressions rules mesh)
fi

dictionary_of() {
  case $1 in
    packets|notation|openface|script) echo "$here/notation.dict" ;;
    mesh) echo "" ;;
    *) echo "$here/json.dict" ;;
  esac
}

mkdir -p "$build/logs"
failed=0
rows=()
for name in "${harnesses[@]}"; do
  binary="$build/fuzz_$name"
  if [ ! -x "$binary" ]; then
    echo "run.sh: $binary is missing; build $build first" >&2
    exit 2
  fi
  work="$build/corpus/$name"
  artifacts="$build/artifacts/$name"
  log="$build/logs/$name.log"
  mkdir -p "$work" "$artifacts"
  dictionary=$(dictionary_of "$name")
  options=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
           -artifact_prefix="$artifacts/")
  [ -n "$dictionary" ] && options+=(-dict="$dictionary")
  echo "fuzz: $name for $seconds s (log: $log)"
  "$binary" "${options[@]}" "$work" "$here/corpus/$name" > "$log" 2>&1
  status=$?
  executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  coverage=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  corpus=$(find "$work" -type f | wc -l)
  found=$(find "$artifacts" -type f | wc -l)
  if [ "$status" -ne 0 ] || [ "$found" -gt 0 ]; then
    failed=1
    echo "fuzz: $name FAILED (exit $status); the input is in $artifacts/:" >&2
    grep -m 5 -E 'ERROR|runtime error|invariant broken|Test unit written' "$log" >&2
  fi
  rows+=("$(printf '%-12s %8s %12s %9s %6s %7s %9s' "$name" "$seconds" "${executions:-?}" \
    "${speed:-?}" "${coverage:-?}" "$corpus" "$found")")
done

printf '\n%-12s %8s %12s %9s %6s %7s %9s\n' harness seconds executions exec/s cov corpus artifacts
printf '%s\n' "${rows[@]}"
if [ "$failed" -ne 0 ]; then
  echo "fuzz: at least one harness found a problem (see above)" >&2
  exit 1
fi
