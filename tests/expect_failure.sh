#!/usr/bin/env bash
# expect_failure.sh PATTERN COMMAND...: passes when COMMAND exits non-zero and its output
# contains PATTERN (a fixed string).
pattern=$1
shift
output=$("$@" 2>&1)
status=$?
printf '%s\n' "$output"
if [ "$status" -eq 0 ]; then
  echo "expected a non-zero exit, got 0"
  exit 1
fi
if ! grep -qF -- "$pattern" <<<"$output"; then
  echo "expected the output to contain: $pattern"
  exit 1
fi
