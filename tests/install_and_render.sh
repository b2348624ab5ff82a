#!/usr/bin/env bash
# install_and_render.sh BUILD_DIR VERSION: installs BUILD_DIR into a temporary prefix and runs the
# installed copy as a user would, from another working folder and with FACSIMILE_DATA_DIR unset:
#  1. `facsimile --version` exits 0 and names VERSION and a commit;
#  2. `facsimile render happiness` exits 0 and writes a PNG;
#  3. with the installed data folder emptied, render fails naming a file in it, which shows the
#     data came from beside the installed binary and not from the source tree.
set -uo pipefail
build_dir=$1
version=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
unset FACSIMILE_DATA_DIR
prefix="$work/prefix"
elsewhere="$work/elsewhere"
mkdir -p "$elsewhere"

fail() {
  echo "FAILED: $*"
  exit 1
}
sanitizer_report() {
  grep -qE 'ERROR: (Address|Leak|Thread)Sanitizer|runtime error: ' <<<"$1"
}

cmake --install "$build_dir" --prefix "$prefix" >"$work/install.log" 2>&1 ||
  { cat "$work/install.log"; fail "cmake --install $build_dir --prefix $prefix"; }
exe="$prefix/bin/facsimile"
[ -x "$exe" ] || fail "no executable at bin/facsimile"
for file in share/facsimile/au_library.json share/facsimile/face/rig.json \
            share/doc/facsimile/LICENSE share/applications/facsimile.desktop; do
  [ -f "$prefix/$file" ] || fail "the install has no $file"
done
ls "$prefix"/share/doc/facsimile/third_party/*/NOTICE >/dev/null 2>&1 ||
  fail "the install has no third-party NOTICE under share/doc/facsimile/third_party"
echo "installed into $prefix"

cd "$elsewhere" || fail "cd $elsewhere"
output=$("$exe" --version 2>&1)
status=$?
printf '%s\n' "$output"
[ "$status" -eq 0 ] || fail "facsimile --version exited $status"
grep -qE "^facsimile ${version//./\\.} \(commit [^ )]+\)$" <<<"$output" ||
  fail "--version should print 'facsimile $version (commit ...)'"

output=$("$exe" render happiness -o h.png --size 160x120 2>&1)
status=$?
printf '%s\n' "$output"
[ "$status" -eq 0 ] || fail "the installed facsimile render exited $status"
sanitizer_report "$output" && fail "a sanitizer report"
[ -s h.png ] || fail "render wrote no h.png in the working folder"
[ "$(head -c 8 h.png | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] ||
  fail "h.png is not a PNG"
echo "rendered h.png ($(stat -c %s h.png) bytes) from $elsewhere"

rm -r "${prefix:?}"/share/facsimile/*
output=$("$exe" render happiness -o missing.png --size 160x120 2>&1)
status=$?
printf '%s\n' "$output"
[ "$status" -ne 0 ] || fail "render with the installed data folder emptied should fail"
sanitizer_report "$output" && fail "a sanitizer report"
grep -qF "$prefix/share/facsimile/" <<<"$output" ||
  fail "the failure should name a file in the installed data folder $prefix/share/facsimile"
echo "the installed copy reads its data from $prefix/share/facsimile"
