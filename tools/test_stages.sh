#!/usr/bin/env bash
# The stages of `make test` after the normal build (Makefile, docs/reliability.md):
#
#   normal tests, then the .deb       | beside them: the ASan+UBSan build (nice 19)
#   the ASan+UBSan tests              | beside them: the TSan build (nice 19)
#   the TSan tests
#
# A stage that runs tests leaves a core idle much of the time (paced streams, sockets,
# timeouts); the build beside it uses that time. At nice 19 it takes a core only when the tests
# leave it, so the tests run as they would alone. Its output is held in a log and printed when it
# ends, so the CI log reads stage by stage. Every stage must pass; the first failure fails the run
# (a build beside a failed stage is still waited for, so nothing is left running).
#
# Usage: MAKE=make tools/test_stages.sh ASAN_DIR TSAN_DIR
set -uo pipefail

make_command=${MAKE:-make}
asan_dir=${1:?usage: tools/test_stages.sh ASAN_DIR TSAN_DIR}
tsan_dir=${2:?usage: tools/test_stages.sh ASAN_DIR TSAN_DIR}

now() { date +%T; }

# Runs a stage in the foreground; returns its status.
run_stage() {
    local name=$1
    shift
    echo "test: $name starts at $(now)"
    "$@"
    local status=$?
    echo "test: $name ended at $(now) (exit status $status)"
    return "$status"
}

beside_pid=
beside_name=
beside_log=
# Starts a build beside the next stages, at nice 19, its output into a log.
start_beside() {
    beside_name=$1
    beside_log=$2
    shift 2
    mkdir -p "$(dirname "$beside_log")"
    echo "test: $beside_name starts at $(now), beside the next stage at nice 19 (output when it ends)"
    nice -n 19 "$@" >"$beside_log" 2>&1 &
    beside_pid=$!
}

# Waits for the build started beside; prints its output; returns its status.
finish_beside() {
    wait "$beside_pid"
    local status=$?
    echo "test: $beside_name: its output ($beside_log):"
    cat "$beside_log"
    echo "test: $beside_name ended by $(now) (exit status $status)"
    return "$status"
}

fail() {
    echo "test: FAILED: $1" >&2
    exit 1
}

start_beside "ASan+UBSan build" "$asan_dir/build.log" "$make_command" --no-print-directory build-asan
normal_status=0
run_stage "normal tests" "$make_command" --no-print-directory test-normal || normal_status=$?
if [ "$normal_status" -eq 0 ]; then
    run_stage ".deb (CPack, from the same Release build)" "$make_command" --no-print-directory package ||
        normal_status=$?
fi
finish_beside || fail "the ASan+UBSan build"
[ "$normal_status" -eq 0 ] || fail "the normal tests or the .deb"

start_beside "TSan build" "$tsan_dir/build.log" "$make_command" --no-print-directory build-tsan
asan_status=0
run_stage "ASan+UBSan tests" "$make_command" --no-print-directory run-asan || asan_status=$?
finish_beside || fail "the TSan build"
[ "$asan_status" -eq 0 ] || fail "the ASan+UBSan tests"

run_stage "TSan tests" "$make_command" --no-print-directory run-tsan || fail "the TSan tests"
echo "test: every stage passed at $(now)"
