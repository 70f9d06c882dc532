#!/usr/bin/env bash
# Peak RSS (/usr/bin/time -v) of `charanim animate` for 48 and 480 frames in every format
# (METRICS.md "peak RSS"): memory must not grow with the frame count.
# Usage: scripts/measure_rss.sh [PICTURE]   (default: the example, scaled to 240×320)
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
convert "${1:-build/example/wizard.png}" -resize 240x320 "$tmp/in.png"
printf '%-6s %14s %14s %8s\n' format rss_48_kb rss_480_kb ratio
for f in gif webp mp4 png null; do
  declare -A kb=()
  for n in 48 480; do
    mkdir -p "$tmp/$f$n"
    args=(-o "$tmp/$f$n/o.$f")
    [ "$f" = null ] && args=(--format null)
    /usr/bin/time -v build/charanim animate "$tmp/in.png" "${args[@]}" --frames "$n" -q 2> "$tmp/time.txt"
    kb[$n]=$(awk '/Maximum resident/ {print $NF}' "$tmp/time.txt")
  done
  awk -v f="$f" -v a="${kb[48]}" -v b="${kb[480]}" 'BEGIN { printf "%-6s %14d %14d %8.3f\n", f, a, b, b / a }'
done
