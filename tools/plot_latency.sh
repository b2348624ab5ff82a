#!/usr/bin/env bash
# The plot of docs/benchmarks.md "Glass to glass": payload bit/s against the p95 delay of every
# stream mode at equal error. For each largest miss T (0.05, 0.1, 0.15, 0.2): keyframes and live
# at --tolerance T, changes at --step 2T (its largest miss is half a step; its delay measured
# against T too). The paper's full stream is one point (no error; its delay measured against
# 0.1).
# Modelled figures (`facsimile encode --json`, pose and gaze included), deterministic.
#
# Usage: tools/plot_latency.sh [FACSIMILE] [CLIP] [OUT.png]
# Needs gnuplot and jq (third_party/install_deps.sh installs them).
set -euo pipefail

here="$(cd "$(dirname "$0")/.." && pwd)"
facsimile="${1:-$here/build/app/facsimile}"
clip="${2:-$here/../shared/fixtures/openface/facsvatar-demo-raw.csv}"
out="${3:-$here/docs/images/latency-bits.png}"
for tool in gnuplot jq; do
  command -v "$tool" >/dev/null || { echo "plot_latency: $tool is missing (third_party/install_deps.sh)" >&2; exit 1; }
done
[ -x "$facsimile" ] || { echo "plot_latency: no facsimile at $facsimile (make build)" >&2; exit 1; }
[ -f "$clip" ] || { echo "plot_latency: no clip at $clip" >&2; exit 1; }

data="$(mktemp -d)"
trap 'rm -rf "$data"' EXIT
row() {  # MODE FILE ARGS...: one line "delay_ms bits error" from encode --json
  local file="$1"; shift
  "$facsimile" encode "$clip" "$@" --json 2>/dev/null |
    jq -r 'if type == "array" then .[] else . end |
           "\(.latency_p95_s * 1000) \(.bits_per_second) \(.mean_abs_error) \(.tolerance // ((.step // 0) / 2))"' \
      >>"$file"
}
row "$data/full" --mode full
for t in 0.05 0.1 0.15 0.2; do
  row "$data/changes" --mode changes --tolerance "$t" --step "$(echo "$t" | awk '{printf "%g", $1 * 2}')"
done
row "$data/keyframes" --mode keyframes --tolerance 0.05,0.1,0.15,0.2
row "$data/live" --mode live --tolerance 0.05,0.1,0.15,0.2

gnuplot <<PLOT
set terminal pngcairo size 900,560 font "sans,11"
set output "$out"
set title "AU stream modes on the real OpenFace clip: payload against delay, at equal largest miss"
set xlabel "p95 delay from a source frame to the face showing it (ms, modelled)"
set ylabel "payload (bit/s)"
set logscale y
set yrange [500:30000]
set xrange [-40:1300]
set grid
set key top right
set label "labels: largest miss (AU intensity)" at graph 0.02, graph 0.05
plot "$data/full" using 1:2 with points pt 7 ps 1.6 title "full (the paper's)", \
     "$data/changes" using 1:2 with linespoints pt 5 title "changes (step 2x miss)", \
     "$data/changes" using 1:2:(sprintf("%g", \$4)) with labels offset 2.5,0.6 notitle, \
     "$data/keyframes" using 1:2 with linespoints pt 9 title "keyframes", \
     "$data/keyframes" using 1:2:(sprintf("%g", \$4)) with labels offset 2.5,0.6 notitle, \
     "$data/live" using 1:2 with linespoints pt 11 title "live", \
     "$data/live" using 1:2:(sprintf("%g", \$4)) with labels offset 2.5,0.6 notitle
PLOT
echo "plot_latency: wrote $out"
for f in full changes keyframes live; do
  echo "$f (p95 delay ms, bit/s, mean error, largest miss):"
  sed 's/^/  /' "$data/$f"
done
