#!/usr/bin/env bash
# serve_restart_play.sh FACSIMILE SCRIPT: `play --reconnect` against a server that is stopped
# mid-stream and started again on the same port. Passes when the player says it reconnects,
# plays the second server's stream and exits 0 at its end.
set -u
exe=$1
script=$2
out=$(mktemp -d)
first=
second=
trap 'kill $first $second 2>/dev/null; rm -rf "$out"' EXIT

wait_for() {  # wait_for FILE PATTERN: up to 20 s
  for _ in $(seq 400); do
    grep -q "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  echo "timed out waiting for '$2' in $1:"; cat "$1"; exit 1
}

"$exe" serve "$script" --port 0 --loop --rate 20 > "$out/first.log" 2>&1 &
first=$!
wait_for "$out/first.log" '^listening on '
port=$(sed -n 's/^listening on .*:\([0-9]*\)$/\1/p' "$out/first.log" | head -1)

timeout 120 "$exe" play "$port" --speed 20 --reconnect 5 > "$out/play.log" 2>&1 &
player=$!
wait_for "$out/first.log" 'connected (client 1)'
sleep 1
kill -TERM "$first"
wait "$first"
first=
"$exe" serve "$script" --port "$port" --rate 20 > "$out/second.log" 2>&1 &
second=$!

wait "$player"
status=$?
cat "$out/play.log"
if ! grep -q "reconnecting to 127.0.0.1:$port (session 2) after: " "$out/play.log"; then
  echo "play did not say that it reconnected"
  exit 1
fi
if ! grep -q ": ended after .*; played 7 of 7 packets received" "$out/play.log"; then
  echo "the second session did not play the whole stream to its end"
  exit 1
fi
exit $status
