#!/usr/bin/env bash
# Renders the demo report headless in Chromium and saves a full-page screenshot, so a person
# can check what the report shows. Run by hand (not by CI):
#   bash examples/screenshot.sh [OUT_DIR]
# Needs Debian's `chromium` package (apt-get install chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-beobot-out}"
cargo run --release -q -p beobot-examples -- demo --out "$out"
page="$(cd "$out" && pwd)/report.html"
profile="$(mktemp -d)"
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$profile" --hide-scrollbars --window-size=1200,3000 \
    --screenshot="$out/report.png" "file://$page"
rm -rf "$profile"
echo "screenshot: $out/report.png"
