#!/bin/sh
# Opens a run's report.html in headless Debian chromium: every <img> must load (none broken) and
# show something (none blank: luminance spread of the decoded image), and a full-page screenshot
# must not be blank. Exit 77 (ctest: skipped, with the reason) when chromium cannot run here.
# Usage: report_in_chromium.sh RAPR PNG_STAT OUT_DIR SCENARIO.yaml
set -u
RAPR=$1 STAT=$2 OUT=$3 SCENARIO=$4
CHROMIUM=${RAPR_CHROMIUM:-chromium}
if ! command -v "$CHROMIUM" >/dev/null 2>&1; then
  echo "SKIPPED: $CHROMIUM not found (apt-get install chromium, see scripts/setup.sh)"
  exit 77
fi
rm -rf "$OUT" && mkdir -p "$OUT" || exit 1
"$RAPR" run "$SCENARIO" --quiet --out "$OUT/run" --report > "$OUT/run.txt" 2>&1 || { cat "$OUT/run.txt"; exit 1; }
REPORT="$OUT/run/report.html"
[ -s "$REPORT" ] || { echo "FAIL: no $REPORT"; exit 1; }
IMGS=$(grep -o '<img ' "$REPORT" | wc -l)
[ "$IMGS" -gt 0 ] || { echo "FAIL: the report has no images"; exit 1; }
# The check runs in the browser on a copy of the report (the report itself carries no script).
sed 's|</body>|<script>\
window.addEventListener("load", function () {\
  var imgs = document.images, ok = 0, bad = 0, blank = 0;\
  var c = document.createElement("canvas"); c.width = 64; c.height = 48;\
  var g = c.getContext("2d");\
  for (var i = 0; i < imgs.length; ++i) {\
    var im = imgs[i];\
    if (!im.complete \|\| im.naturalWidth === 0) { bad++; continue; }\
    g.clearRect(0, 0, 64, 48); g.drawImage(im, 0, 0, 64, 48);\
    var d = g.getImageData(0, 0, 64, 48).data, s = 0, s2 = 0, n = 64 * 48;\
    for (var k = 0; k < d.length; k += 4) { var l = 0.299 * d[k] + 0.587 * d[k + 1] + 0.114 * d[k + 2]; s += l; s2 += l * l; }\
    var sd = Math.sqrt(Math.max(0, s2 / n - (s / n) * (s / n)));\
    if (sd < 2) blank++; else ok++;\
  }\
  var p = document.createElement("pre"); p.id = "imgcheck";\
  p.textContent = "IMGCHECK total=" + imgs.length + " ok=" + ok + " bad=" + bad + " blank=" + blank;\
  document.body.appendChild(p);\
});\
</script></body>|' "$REPORT" > "$OUT/run/check.html"
FLAGS="--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run --hide-scrollbars"
"$CHROMIUM" $FLAGS --virtual-time-budget=15000 --dump-dom "file://$(realpath "$OUT/run/check.html")" \
  > "$OUT/dom.html" 2> "$OUT/chromium.err"
RC=$?
if [ $RC -ne 0 ] || [ ! -s "$OUT/dom.html" ]; then
  echo "SKIPPED: chromium could not run here (exit $RC): $(grep -v '^$' "$OUT/chromium.err" | tail -3 | tr '\n' ' ')"
  exit 77
fi
LINE=$(grep -o '<pre id="imgcheck">IMGCHECK[^<]*' "$OUT/dom.html" | sed 's/.*>//' | head -1)
echo "$IMGS images in the report; browser: $LINE"
[ -n "$LINE" ] || { echo "FAIL: the in-browser check did not run"; exit 1; }
[ "$LINE" = "IMGCHECK total=$IMGS ok=$IMGS bad=0 blank=0" ] || { echo "FAIL: broken or blank images"; exit 1; }
"$CHROMIUM" $FLAGS --window-size=1280,2400 --screenshot="$OUT/screenshot.png" "file://$(realpath "$REPORT")" \
  > /dev/null 2>> "$OUT/chromium.err"
[ -s "$OUT/screenshot.png" ] || { echo "FAIL: no screenshot"; exit 1; }
STATS=$("$STAT" "$OUT/screenshot.png") || exit 1
echo "screenshot $OUT/screenshot.png: $STATS (width height luminance-stddev)"
echo "$STATS" | awk '{ exit !($1 == 1280 && $3 > 10) }' || { echo "FAIL: blank screenshot"; exit 1; }
echo "PASS"
