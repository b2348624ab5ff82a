#!/usr/bin/env bash
# publish_relay_play.sh FACSIMILE SOURCE: the NATS path as a user runs it (docs/scaling.md): a
# nats-server of its own on a free port, `facsimile relay` on it, `facsimile play` on the relay,
# then `facsimile serve SOURCE --publish`; passes when play exits 0 having played every packet.
# Exits 77 (skipped) only where nats-server is not installed.
set -u
exe=$1
source=$2
nats=$(command -v nats-server || ls /usr/sbin/nats-server 2>/dev/null)
if [ -z "$nats" ]; then
  echo "skipped: nats-server is not installed (third_party/install_deps.sh installs it)"
  exit 77
fi
out=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait; rm -rf "$out"' EXIT

# Waits until FILE has a line matching PATTERN (at most 10 s); prints the first match.
wait_for() {
  for _ in $(seq 200); do
    grep -m1 -e "$2" "$1" && return 0
    sleep 0.05
  done
  echo "no '$2' in $1:"; cat "$1"; return 1
}

"$nats" -a 127.0.0.1 -p -1 > "$out/nats.log" 2>&1 &
pids+=($!)
line=$(wait_for "$out/nats.log" "Listening for client connections on") || exit 1
nats_port=${line##*:}
subject=face.e2e

"$exe" relay "nats://127.0.0.1:$nats_port/$subject" --port 0 --threads 2 > "$out/relay.log" 2>&1 &
pids+=($!)
line=$(wait_for "$out/relay.log" "^listening on ") || exit 1
relay_port=${line##*:}

timeout 60 "$exe" play "$relay_port" --speed 20 --stats "$out/stats.json" > "$out/play.log" 2>&1 &
player=$!
wait_for "$out/relay.log" "connected (client 1)" > /dev/null || exit 1

"$exe" serve "$source" --port 0 --rate 20 --publish "nats://127.0.0.1:$nats_port/$subject" \
  > "$out/serve.log" 2>&1 &
pids+=($!)
wait $player
status=$?
echo "== relay"; cat "$out/relay.log"
echo "== serve"; cat "$out/serve.log"
echo "== play (exit $status)"; tail -5 "$out/play.log"
head -40 "$out/stats.json" 2>/dev/null
exit $status
