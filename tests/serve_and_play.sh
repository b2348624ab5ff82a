#!/usr/bin/env bash
# serve_and_play.sh FACSIMILE SOURCE [PLAY OPTIONS...]: serves SOURCE on a free loopback port,
# plays it headless to the end, and passes when play exits 0 having played every packet.
# $SERVE_OPTIONS, when set, are passed to serve (e.g. "--mode keyframes --rate 250").
set -u
exe=$1
source=$2
shift 2
out=$(mktemp -d)
trap 'kill "$server" 2>/dev/null; rm -rf "$out"' EXIT
# shellcheck disable=SC2086 # the options are meant to split into words
"$exe" serve "$source" --port 0 ${SERVE_OPTIONS:-} > "$out/serve.log" 2>&1 &
server=$!
for _ in $(seq 100); do
  grep -q '^listening on ' "$out/serve.log" && break
  sleep 0.05
done
port=$(sed -n 's/^listening on .*:\([0-9]*\)$/\1/p' "$out/serve.log" | head -1)
if [ -z "$port" ]; then
  echo "the server did not start:"; cat "$out/serve.log"; exit 1
fi
timeout 120 "$exe" play "$port" --stats "$out/stats.json" "$@"
status=$?
cat "$out/stats.json" 2>/dev/null | head -40
exit $status
