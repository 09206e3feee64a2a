#!/usr/bin/env bash
# Renders an HTML report (srmpc report) in headless Chromium and checks that it really renders:
#   1. the DOM Chromium builds holds a <table> and at least --min-images embedded PNG images
#      (data:image/png;base64 URIs) and no http(s) reference;
#   2. a screenshot is not blank: at least 1 % of its pixels differ from the background colour
#      and it has at least 16 distinct colours (PIL, from python3-matplotlib's dependencies; without
#      it, the PNG must be larger than 10 kB — a blank page compresses to a few kB).
#
# usage: scripts/check_report_renders.sh REPORT.html [--min-images N] [--screenshot OUT.png]
#                                        [--window-size W,H]
# exit 0 renders, 1 does not, 2 usage, 77 Chromium is not installed (a test harness skips).
set -euo pipefail

usage() { echo "usage: $0 REPORT.html [--min-images N] [--screenshot OUT.png] [--window-size W,H]" >&2; exit 2; }

[ $# -ge 1 ] || usage
html="$1"; shift
min_images=0
shot_out=""
window="1280,2000"
while [ $# -gt 0 ]; do
  case "$1" in
    --min-images) min_images="${2:?}"; shift 2 ;;
    --screenshot) shot_out="${2:?}"; shift 2 ;;
    --window-size) window="${2:?}"; shift 2 ;;
    *) usage ;;
  esac
done
[ -f "$html" ] || { echo "check_report_renders: '$html' does not exist" >&2; exit 1; }

chromium_bin="${CHROMIUM:-}"
if [ -z "$chromium_bin" ]; then
  for c in chromium chromium-browser google-chrome; do
    if command -v "$c" >/dev/null 2>&1; then chromium_bin="$(command -v "$c")"; break; fi
  done
fi
if [ -z "$chromium_bin" ]; then
  echo "check_report_renders: chromium is not installed (Debian package chromium)" >&2
  exit 77
fi

tmp="$(mktemp -d "${TMPDIR:-/tmp}/srmpc_render.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
url="file://$(cd "$(dirname "$html")" && pwd)/$(basename "$html")"
# A private profile and no background services: the check must not touch the network or the
# user's browser profile. --no-sandbox because CI runs as root.
flags=(--headless --disable-gpu --no-sandbox --no-first-run --disable-extensions
       --disable-background-networking --disable-sync --disable-component-update
       --user-data-dir="$tmp/profile" --hide-scrollbars)

if ! timeout 180 "$chromium_bin" "${flags[@]}" --dump-dom "$url" >"$tmp/dom.html" 2>"$tmp/dom.log"; then
  echo "check_report_renders: chromium --dump-dom failed:" >&2; tail -5 "$tmp/dom.log" >&2; exit 1
fi
if ! grep -q "<table" "$tmp/dom.html"; then
  echo "check_report_renders: the rendered DOM has no <table>" >&2; exit 1
fi
images=$( (grep -o 'src="data:image/png;base64,' "$tmp/dom.html" || true) | wc -l)
if [ "$images" -lt "$min_images" ]; then
  echo "check_report_renders: $images embedded image(s) in the DOM, expected at least $min_images" >&2
  exit 1
fi
if grep -Eqi '(src|href)="https?:' "$tmp/dom.html"; then
  echo "check_report_renders: the DOM references an external URL" >&2; exit 1
fi

shot="$tmp/shot.png"
if ! timeout 180 "$chromium_bin" "${flags[@]}" --screenshot="$shot" --window-size="$window" "$url" \
    >"$tmp/shot.log" 2>&1 || [ ! -s "$shot" ]; then
  echo "check_report_renders: chromium --screenshot failed:" >&2; tail -5 "$tmp/shot.log" >&2; exit 1
fi
[ -z "$shot_out" ] || cp "$shot" "$shot_out"

python=/usr/bin/python3
[ -x "$python" ] || python=python3
if "$python" -c "import PIL" >/dev/null 2>&1; then
  "$python" - "$shot" <<'EOF'
import sys
from collections import Counter
from PIL import Image
img = Image.open(sys.argv[1]).convert("RGB")
w, h = img.size
counts = Counter(img.getdata())
background, n_bg = counts.most_common(1)[0]
ink = 1.0 - n_bg / (w * h)
print("check_report_renders: %dx%d screenshot, %.1f %% non-background pixels, %d colours"
      % (w, h, 100 * ink, len(counts)))
if ink < 0.01 or len(counts) < 16:
    print("check_report_renders: the screenshot is (nearly) blank", file=sys.stderr)
    sys.exit(1)
EOF
else
  size=$(stat -c %s "$shot")
  echo "check_report_renders: screenshot $size bytes (PIL missing: size check only)"
  if [ "$size" -le 10240 ]; then
    echo "check_report_renders: the screenshot is (nearly) blank" >&2; exit 1
  fi
fi
echo "check_report_renders: $html renders ($images embedded image(s))"
