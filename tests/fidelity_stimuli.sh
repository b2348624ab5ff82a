#!/usr/bin/env bash
# fidelity_stimuli.sh REPO: make fidelity's stimulus step over the shipped data. Every calibrated
# AU is a stimulus, and each head AU comes with the camera that shows the still head in its pose
# (AU 51 turns the head 40 degrees to its left: the camera goes 40 degrees to its right).
# Skipped (77) where node is not installed; make fidelity needs it, the other tests do not.
set -u
repo=$1
command -v node >/dev/null || { echo "node is not installed: skipped"; exit 77; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
node "$repo/tools/fidelity/report.mjs" stimuli --data-dir "$repo/data" --out-dir "$out" || exit 1
fail=0
expect() { # FILE LINE
  grep -qxF -- "$2" "$out/$1" || { echo "$1 lacks the line '$2'"; fail=1; }
}
expect expressions.txt "fear = fear"
expect single_aus.txt "AU27 = 27"
expect single_aus.txt "AU55 = 55"
# Each AU at the intensities below E too, in the order the report reads them.
expect single_au_series.txt "AU27A = 27A"
expect single_au_series.txt "AU27D = 27D"
singles=$(grep -c '^AU' "$out/single_aus.txt")
series=$(grep -c '^AU' "$out/single_au_series.txt")
[ "$series" = $((4 * singles)) ] || { echo "single_au_series.txt has $series lines for $singles AUs"; fail=1; }
[ "$(grep '^AU' "$out/single_au_series.txt" | head -4 | tr '\n' ' ')" = "AU1A = 1A AU1B = 1B AU1C = 1C AU1D = 1D " ] ||
  { echo "single_au_series.txt does not start with AU 1 at A to D"; fail=1; }
expect head_poses.txt "51 -40 0 0"
expect head_poses.txt "52 40 0 0"
expect head_poses.txt "53 0 -40 0"
expect head_poses.txt "54 0 40 0"
expect head_poses.txt "55 0 0 40"
expect head_poses.txt "56 0 0 -40"
# Only rotations: the head's forward and back moves and the eyes have no such view.
if grep -qE '^(57|58|6[1-4]) ' "$out/head_poses.txt"; then
  echo "head_poses.txt lists an AU that does not turn the head:"; cat "$out/head_poses.txt"; fail=1
fi
[ "$fail" = 0 ] && echo "the stimuli and head poses are the shipped library's"
exit "$fail"
