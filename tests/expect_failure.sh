#!/usr/bin/env bash
# expect_failure.sh PATTERN COMMAND...: passes when COMMAND exits non-zero and its output
# contains PATTERN (a fixed string). A sanitizer report is never the expected failure.
pattern=$1
shift
output=$("$@" 2>&1)
status=$?
printf '%s\n' "$output"
if [ "$status" -eq 0 ]; then
  echo "expected a non-zero exit, got 0"
  exit 1
fi
if grep -qE 'ERROR: (Address|Leak|Thread)Sanitizer|runtime error: ' <<<"$output"; then
  echo "the command failed in a sanitizer, not with the expected message"
  exit 1
fi
if ! grep -qF -- "$pattern" <<<"$output"; then
  echo "expected the output to contain: $pattern"
  exit 1
fi
