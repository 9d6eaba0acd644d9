#!/usr/bin/env bash
# Native smoke test: start the release editor on its default character under
# Xvfb, wait for its window, take a screenshot of the screen and check that
# it is not blank (it must show many distinct colours). Then size the window
# to 1024 x 768 and check the layout the editor reports (ARAP_LAYOUT_REPORT)
# as the browser test does (layout.mjs: nothing overlaps or is cut off, the
# canvas has >= 60 %, the toolbars hold one row).
#
#   ARAP_EDITOR=path/to/arap-editor bash tests/native/smoke.sh
#
# Needs xvfb-run, xdotool, ImageMagick (import, convert) and node. Writes
# tests/native/out/shot.png, shot-1024x768.png and layout.json.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
editor="${ARAP_EDITOR:-$here/../../target/release/arap-editor}"
out="$here/out"
mkdir -p "$out"
rm -f "$out/shot.png" "$out/shot-1024x768.png" "$out/layout.json" "$out/editor.log"

for tool in xvfb-run xdotool /usr/bin/import /usr/bin/convert node; do
  command -v "$tool" >/dev/null || { echo "smoke: $tool is missing (apt-get install xvfb xdotool imagemagick)" >&2; exit 1; }
done
[ -x "$editor" ] || { echo "smoke: no editor binary at $editor (cargo build --release -p arap-editor)" >&2; exit 1; }

# Everything below runs inside the virtual X server.
inner='
set -u
ARAP_LAYOUT_REPORT="$OUT/layout.json" "$EDITOR_BIN" >"$OUT/editor.log" 2>&1 &
pid=$!
trap "kill $pid 2>/dev/null; wait $pid 2>/dev/null" EXIT
win=""
for _ in $(seq 1 120); do
  if ! kill -0 $pid 2>/dev/null; then echo "smoke: the editor exited early:" >&2; cat "$OUT/editor.log" >&2; exit 1; fi
  win=$(xdotool search --onlyvisible --name "arap editor" 2>/dev/null | head -n1 || true)
  [ -n "$win" ] && break
  sleep 0.5
done
[ -n "$win" ] || { echo "smoke: no editor window after 60 s" >&2; cat "$OUT/editor.log" >&2; exit 1; }
# Let it draw a few frames.
sleep 3
/usr/bin/import -window root "$OUT/shot.png"
kill -0 $pid || { echo "smoke: the editor died" >&2; exit 1; }
# The layout at 1024 x 768 (no window manager here: the size is what we ask).
rm -f "$OUT/layout.json"
xdotool windowsize "$win" 1024 768
for _ in $(seq 1 20); do
  sleep 0.5
  grep -q "\"window\":\[0.0,0.0,1024.0,768.0\]" "$OUT/layout.json" 2>/dev/null && break
done
sleep 1
/usr/bin/import -window "$win" "$OUT/shot-1024x768.png"
kill -0 $pid || { echo "smoke: the editor died after a resize" >&2; exit 1; }
'
EDITOR_BIN="$editor" OUT="$out" xvfb-run -a -s "-screen 0 1280x800x24" bash -c "$inner"

colours=$(/usr/bin/convert "$out/shot.png" -format %k info:)
echo "smoke: screenshot $out/shot.png has $colours distinct colours"
if [ "$colours" -lt 50 ]; then
  echo "smoke: the screenshot looks blank" >&2
  exit 1
fi
[ -s "$out/layout.json" ] || { echo "smoke: the editor wrote no layout report" >&2; exit 1; }
node "$here/layout.mjs" "$out/layout.json" 1024 768
echo "smoke: ok"
