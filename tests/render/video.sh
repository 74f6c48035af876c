#!/bin/sh
# rapr report --video: an MP4 of a short run through ffmpeg, checked with ffprobe (frame count and
# size). Exit 77 (ctest: skipped, with the reason) when ffmpeg/ffprobe are not installed.
# Usage: video.sh RAPR OUT_DIR SCENARIO.yaml
set -u
RAPR=$1 OUT=$2 SCENARIO=$3
for p in ffmpeg ffprobe; do
  command -v $p > /dev/null 2>&1 || { echo "SKIPPED: $p not found (apt-get install ffmpeg)"; exit 77; }
done
rm -rf "$OUT" && mkdir -p "$OUT" || exit 1
"$RAPR" run "$SCENARIO" --quiet --out "$OUT/run" --video > "$OUT/run.txt" 2>&1 || { cat "$OUT/run.txt"; exit 1; }
[ -s "$OUT/run/run.mp4" ] || { echo "FAIL: no run.mp4"; cat "$OUT/run.txt"; exit 1; }
INFO=$(ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=width,height,nb_read_frames -of csv=p=0 "$OUT/run/run.mp4")
echo "run.mp4: $INFO (width,height,frames)"
# 1.5 s at 25 fps: 38 frames of 640x480.
[ "$INFO" = "640,480,38" ] || { echo "FAIL: expected 640,480,38"; exit 1; }
grep -q '<video' "$OUT/run/report.html" || { echo "FAIL: the report does not show the video"; exit 1; }
echo PASS
