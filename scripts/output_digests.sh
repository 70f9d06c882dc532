#!/usr/bin/env bash
# Prints one line per picture: its name, the exit code of `charanim animate PICTURE -o f.png`
# with defaults (PNG frames) and one SHA-256 over all its frames, for the bundled example and
# every picture of ../shared/data. Two runs' outputs compared with diff show whether a change
# kept the animation byte for byte.
# Usage: scripts/output_digests.sh [CHARANIM] [DATA_DIR] > digests.txt   (CHARANIM_JOBS=2)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${1:-build/charanim}")
data=${2:-../shared/data}
jobs=${CHARANIM_JOBS:-$(nproc)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

pictures() {
  [ -f build/example/cartoon.png ] && echo build/example/cartoon.png
  [ -d "$data" ] || return 0
  find "$data" -type f \( -name '*.png' -o -name '*.jpg' \) \
    ! -name '*.mask.png' ! -name '*.ignore.png' ! -name '*.alpha.png' ! -name '*.trimap.png' \
    ! -name '*.flow.png' | sort
}

digest_one() {
  local bin=$1 work=$2 picture=$3 name dir rc
  name=$(echo "$picture" | tr '/' '_')
  dir="$work/$name"
  mkdir -p "$dir"
  rc=0
  "$bin" animate "$picture" -o "$dir/f.png" -q >/dev/null 2>&1 || rc=$?
  echo "$picture $rc $(cat "$dir"/f-*.png 2>/dev/null | sha256sum | cut -c1-16)"
  rm -rf "$dir"
}
export -f digest_one

pictures | xargs -P "$jobs" -I{} bash -c 'digest_one "$@"' _ "$bin" "$work" {} | sort
