#!/usr/bin/env bash
# Renders a generated HTML report in headless Chromium and checks that the
# charts and tables are in the rendered page, and that a screenshot is not blank.
set -euo pipefail
maker="$1"; out="$2"
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then echo "chromium not installed (scripts/setup installs it)"; exit 77; fi
rm -rf "$out"; mkdir -p "$out"
"$maker" "$out"
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
       --disable-component-update --disable-sync --user-data-dir="$out/profile" --window-size=1200,1600)
"$chromium" "${flags[@]}" --dump-dom "file://$out/report.html" > "$out/dom.html" 2>"$out/chromium.log"
for needle in '<table id="results">' '<svg class="curve"' 'class="series" data-strategy="vireskill"' \
              'class="series" data-strategy="voxposer"' '<td class="l">overall</td>' 'data:image/png;base64,'; do
  grep -qF "$needle" "$out/dom.html" || { echo "rendered report lacks: $needle"; exit 1; }
done
# Two strategies x (overall + 2 groups) curves.
n=$(grep -o 'class="series"' "$out/dom.html" | wc -l)
[ "$n" -eq 6 ] || { echo "expected 6 curves, found $n"; exit 1; }
"$chromium" "${flags[@]}" --screenshot="$out/report.png" "file://$out/report.html" 2>>"$out/chromium.log"
size=$(stat -c %s "$out/report.png")
[ "$size" -gt 20000 ] || { echo "screenshot is suspiciously small ($size bytes)"; exit 1; }
echo "report renders in chromium: 6 curves, tables present, screenshot $size bytes"
