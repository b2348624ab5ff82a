#!/usr/bin/env bash
# check_exit.sh COMMAND...: runs COMMAND with its output as it is, and says so when it exits
# non-zero. Tests matched by their output (PASS_REGULAR_EXPRESSION, which ignores the exit status)
# run through it and fail on that line (FAIL_REGULAR_EXPRESSION), so a command that printed the
# right words and then failed does not pass.
"$@"
status=$?
if [ "$status" -ne 0 ]; then
  echo "check_exit: the command failed with exit status $status"
fi
exit "$status"
