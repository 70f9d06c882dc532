#!/usr/bin/env bash
# Regenerates what README.md shows from the built tool: the frame strips of the bundled example
# and of the Mona Lisa, the extraction overlays, the inspect pictures of both (docs/images/) and
# the help text between the <!-- help:begin/end --> markers.
# Usage: scripts/readme_assets.sh   (after scripts/setup.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

build/charanim animate build/example/cartoon.png -o "$tmp/f.png" --frames 24 -q
# Frames 0, 3, 6, 9, 12 of 24: from key pose A to key pose B (the ping-pong's first half).
convert "$tmp"/f-000.png "$tmp"/f-003.png "$tmp"/f-006.png "$tmp"/f-009.png "$tmp"/f-012.png \
  -resize 50% +append docs/images/example_strip.png

# A painting from ../shared/data (public domain): frames 0, 3, 6, 9, 12 of the Mona Lisa.
mona=../shared/data/portraits/painting_mona-lisa.jpg
if [ -f "$mona" ]; then
  build/charanim animate "$mona" -o "$tmp/m.png" --frames 24 -q
  convert "$tmp"/m-000.png "$tmp"/m-003.png "$tmp"/m-006.png "$tmp"/m-009.png "$tmp"/m-012.png \
    -resize 30% +append docs/images/mona_lisa_strip.png
else
  echo "readme_assets: $mona not found: docs/images/mona_lisa_strip.png left as it is" >&2
fi

# What the extraction finds (charanim extract --overlay): regions, box and matte outline, on the
# bundled example and on two pictures from ../shared/data (public domain, CC0).
build/charanim extract build/example/cartoon.png -o "$tmp/matte.png" --overlay "$tmp/o.png" -q
convert "$tmp/o.png" -resize 50% docs/images/extract_overlay_cartoon.png
for pair in "painting_mona-lisa.jpg:extract_overlay_monalisa.png" "skimage_chelsea.png:extract_overlay_chelsea.png"; do
  src=../shared/data/portraits/${pair%%:*}
  if [ -f "$src" ]; then
    build/charanim extract "$src" -o "$tmp/matte.png" --overlay "$tmp/o.png" -q
    convert "$tmp/o.png" -resize 360x360 docs/images/${pair##*:}
  else
    echo "readme_assets: $src not found: docs/images/${pair##*:} left as it is" >&2
  fi
done

# What the correspondence stage sees (charanim inspect): matched feature blocks and the anchors.
mkdir -p "$tmp/inspect"
build/charanim inspect build/example/cartoon.png -o "$tmp/inspect" -q
convert "$tmp/inspect/4-matches.png" -resize 50% docs/images/example_matches.png
convert "$tmp/inspect/5-anchors.png" -resize 60% docs/images/example_anchors.png
if [ -f "$mona" ]; then
  mkdir -p "$tmp/inspect-mona"
  build/charanim inspect "$mona" -o "$tmp/inspect-mona" -q
  convert "$tmp/inspect-mona/4-matches.png" -resize 50% docs/images/mona_lisa_matches.png
  convert "$tmp/inspect-mona/5-anchors.png" -resize 45% docs/images/mona_lisa_anchors.png
fi

{
  echo '<!-- help:begin -->'
  echo '```text'
  echo '$ charanim --help'
  build/charanim --help | sed 's/[[:space:]]*$//'
  for sub in $(build/charanim --help | awk '/^Subcommands:/{f=1;next} f&&NF{print $1}'); do
    echo
    echo "\$ charanim $sub --help"
    build/charanim "$sub" --help | sed 's/[[:space:]]*$//'
  done
  echo '```'
  echo '<!-- help:end -->'
} > "$tmp/help.md"
python3 - "$tmp/help.md" <<'PY'
import re, sys
help_text = open(sys.argv[1]).read().rstrip("\n")
readme = open("README.md").read()
readme = re.sub(r"<!-- help:begin -->.*?<!-- help:end -->", lambda m: help_text, readme, flags=re.S)
open("README.md", "w").write(readme)
PY
echo "updated docs/images/ (strips and inspect pictures) and README.md's help section"
