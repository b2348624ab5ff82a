#!/usr/bin/env bash
# make fidelity: renders neutral, the six basic expressions (front and three-quarter) and every
# calibrated AU, reads them with face-api.js and writes docs/fidelity.md and
# docs/images/fidelity_contact_sheet.png (tools/fidelity/README.md).
#
# Environment: BUILD_DIR (default build), FACSIMILE_BIN (default $BUILD_DIR/app/facsimile),
# FACSIMILE_DATA_DIR (the data to measure; default this repo's data/, which the binary is made
# to read too, so the report's lists of AUs and expressions are the ones rendered),
# FIDELITY_RENDER_ARGS (switches added to every render, e.g. --occlusion; the report names them).
# Exits 0 when the measurement ran, whether or not the goal was met.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$repo"
build_dir=$(realpath -m "${BUILD_DIR:-build}")
binary=${FACSIMILE_BIN:-$build_dir/app/facsimile}
data_dir=$(realpath -m "${FACSIMILE_DATA_DIR:-$repo/data}")
work=$build_dir/fidelity
tools=$repo/tools/fidelity
size=640x640
read -r -a render_args <<<"${FIDELITY_RENDER_ARGS:-}"
min_confidence=0.05

die() {
    echo "make fidelity: $*" >&2
    exit 1
}

command -v node >/dev/null || die "node is not installed (Debian: apt-get install nodejs npm)"
node_major=$(node -p 'process.versions.node.split(".")[0]')
[ "$node_major" -ge 18 ] || die "node $(node --version) is too old; the classifier needs node 18 or newer"
[ -x "$binary" ] || die "no facsimile binary at $binary: run make build, or set FACSIMILE_BIN"
[ -f "$data_dir/au_library.json" ] || die "no au_library.json in $data_dir (FACSIMILE_DATA_DIR)"
export FACSIMILE_DATA_DIR=$data_dir

# The packages, at the exact versions of package.json and package-lock.json, into the build
# folder; installed again only when a version differs or the lockfile changed.
mkdir -p "$work"
installed_matches() {
    cmp -s "$tools/package-lock.json" "$work/package-lock.json" || return 1
    node -e '
        const fs = require("fs"), path = require("path");
        const wanted = JSON.parse(fs.readFileSync(process.argv[1], "utf8")).dependencies;
        for (const [name, version] of Object.entries(wanted)) {
            const file = path.join(process.argv[2], "node_modules", name, "package.json");
            if (!fs.existsSync(file) || JSON.parse(fs.readFileSync(file, "utf8")).version !== version) process.exit(1);
        }' "$tools/package.json" "$work"
}
if ! installed_matches; then
    command -v npm >/dev/null || die "npm is not installed (Debian: apt-get install npm)"
    echo "fidelity: installing the classifier's npm packages into $work"
    cp "$tools/package.json" "$tools/package-lock.json" "$work/"
    (cd "$work" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error) ||
        die "npm ci in $work failed (it needs the npm registry once; later runs use what it installed)"
fi
export FIDELITY_MODULES=$work/node_modules

start=$(date +%s)
renders=$work/renders
rm -rf "$renders"
mkdir -p "$renders"
node "$tools/report.mjs" stimuli --data-dir "$data_dir" --out-dir "$work"

render_batch() { # STIMULI OUT_DIR ARGS...
    local stimuli=$1 out=$2
    shift 2
    "$binary" render --batch "$stimuli" --out-dir "$out" "$@" "${render_args[@]}" >"$out.log" 2>&1 ||
        die "render --batch $stimuli failed: $(tail -n 5 "$out.log")"
}
echo "fidelity: rendering with $binary"
for view in front three-quarter; do
    render_batch "$work/expressions.txt" "$renders/$view" --size "$size" --view "$view"
done
render_batch "$work/single_aus.txt" "$renders/aus" --size "$size" --view front
render_batch "$work/single_au_series.txt" "$renders/au_series" --size "$size" --view front
# How far a reading holds: the expressions again with the camera moved a little round each view,
# turned -4 to +4 degrees and raised or lowered 2, into renders/VIEW@YAW,PITCH (offsets from the
# view's own angles); the report counts the views that read as the expression.
nearby_yaw_offsets=(-4 -2 0 2 4)
nearby_pitch_offsets=(-2 0 2)
# The views' own angles (engine/render/camera.cpp; tests/render_angles.sh holds three-quarter to 35, 6).
declare -A view_yaw=([front]=0 [three-quarter]=35)
declare -A view_pitch=([front]=0 [three-quarter]=6)
nearby_offsets=()
for yaw_offset in "${nearby_yaw_offsets[@]}"; do
    for pitch_offset in "${nearby_pitch_offsets[@]}"; do
        [ "$yaw_offset" = 0 ] && [ "$pitch_offset" = 0 ] && continue
        nearby_offsets+=("[$yaw_offset, $pitch_offset]")
        for view in front three-quarter; do
            render_batch "$work/expressions.txt" "$renders/$view@$yaw_offset,$pitch_offset" --size "$size" \
                --view "$view" --yaw $((view_yaw[$view] + yaw_offset)) --pitch $((view_pitch[$view] + pitch_offset))
        done
    done
done

# The neutral head seen from the angle each head AU at E turns it to (yaw and pitch; the rolls are
# the photograph baseline's), into renders/poses/CODE.png.
mkdir -p "$renders/poses"
"$binary" render --size "$size" "${render_args[@]}" -o "$renders/poses/neutral.png" >"$renders/poses.log" 2>&1 ||
    die "render of the neutral head failed: $(tail -n 5 "$renders/poses.log")"
rolls=()
while read -r code camera_yaw camera_pitch roll; do
    if [ "$roll" = 0 ]; then
        "$binary" render --size "$size" --yaw "$camera_yaw" --pitch "$camera_pitch" "${render_args[@]}" -o "$renders/poses/$code.png" \
            >"$renders/poses.log" 2>&1 || die "render of the neutral head for AU $code failed: $(tail -n 5 "$renders/poses.log")"
    else
        rolls+=("$roll")
    fi
done <"$work/head_poses.txt"

echo "fidelity: classifying $(find "$renders" -name '[0-9]*.png' | wc -l) images"
find "$renders" -name '[0-9]*.png' | sort | xargs node "$tools/classify.mjs" --min-confidence "$min_confidence" --mirror \
    >"$work/classified.jsonl" || die "the classifier failed on the renders in $renders"

# What the detector gives photographs of people at the renders' framing, upright and rolled as far
# as the head-tilt AUs roll our head.
node "$tools/photo_baseline.mjs" --neutral "$renders/poses/neutral.png" --rolls "$(IFS=,; echo "${rolls[*]}")" \
    -o "$work/photo_baseline.json" || die "the photograph baseline failed"

# The contact sheet: each view's expressions labelled with what the classifier read.
node "$tools/report.mjs" labels --classified "$work/classified.jsonl" --renders "$renders" \
    --data-dir "$data_dir" --out-dir "$work"
for view in front three-quarter; do
    render_batch "$work/sheet_$view.txt" "$work/sheet_$view" --size 360x360 --view "$view" --columns 7
done
mkdir -p docs/images
node "$tools/report.mjs" stack -o docs/images/fidelity_contact_sheet.png \
    "$work/sheet_front/contact_sheet.png" "$work/sheet_three-quarter/contact_sheet.png"

seconds=$(($(date +%s) - start))
dirty=false
[ -z "$(git status --porcelain -- data engine app 2>/dev/null)" ] || dirty=true
other_binary=false
[ "$(realpath -m "$binary")" = "$build_dir/app/facsimile" ] || other_binary=true
cat >"$work/meta.json" <<EOF
{"date": "$(date -u '+%Y-%m-%d %H:%M UTC')", "commit": "$(git rev-parse --short HEAD)", "dirty": $dirty,
 "command": "$([ -n "${FIDELITY_RENDER_ARGS:-}" ] && printf 'FIDELITY_RENDER_ARGS=%q ' "$FIDELITY_RENDER_ARGS" || true)make fidelity", "render_args": "${FIDELITY_RENDER_ARGS:-}", "other_binary": $other_binary, "seconds": $seconds, "size": "$size",
 "min_confidence": $min_confidence, "nearby_offsets": [$(IFS=,; echo "${nearby_offsets[*]}")],
 "face_api": "$(node -p "require('$FIDELITY_MODULES/@vladmandic/face-api/package.json').version")"}
EOF
node "$tools/report.mjs" markdown --classified "$work/classified.jsonl" --renders "$renders" \
    --data-dir "$data_dir" --meta "$work/meta.json" --baseline "$work/photo_baseline.json" -o docs/fidelity.md
echo "fidelity: wrote docs/fidelity.md and docs/images/fidelity_contact_sheet.png"
