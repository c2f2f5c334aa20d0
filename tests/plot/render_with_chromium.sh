#!/bin/sh
# usage: render_with_chromium.sh PROGD DATA.csv WORKDIR
# Predicts case 2 of DATA with the kinematic baseline, plots it, renders the SVG with headless chromium and
# checks that a non-trivial PNG came out. Exits 77 (skipped) when chromium is not installed.
set -eu
progd=$1 data=$2 work=$3
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
  echo "chromium not installed: skipped"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$progd" predict --model kinematic --data "$data" --out "$work"
"$progd" plot --data "$data" --case 2 --pred "$work/TestMerge_sub.csv" --out "$work/fig.svg"
profile=$(mktemp -d)
timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update \
  --disable-sync --no-first-run --user-data-dir="$profile" --screenshot="$work/fig.png" --window-size=1000,500 \
  "file://$work/fig.svg" > "$work/chromium.log" 2>&1 || true
rm -rf "$profile"
size=$(wc -c < "$work/fig.png" 2>/dev/null || echo 0)
if [ "$size" -lt 5000 ]; then
  echo "chromium produced no usable PNG ($size bytes); log:"
  cat "$work/chromium.log"
  exit 1
fi
echo "rendered $work/fig.png ($size bytes)"
