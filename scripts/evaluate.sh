#!/usr/bin/env bash
# Regenerates docs/evaluation.md: a clean Release build of the committed tree (HEAD, exported to
# a temporary folder, so that uncommitted edits cannot leak in), then tools/evaluate over
# ../shared/data (METRICS.md). Takes about 25 minutes on 2 cores.
#
# Usage: scripts/evaluate.sh [evaluate options, e.g. --mirror-every 2]
# Environment: JOBS (build jobs, default 2), DATA (default ../shared/data), KEEP_BUILD=1 to keep
# the temporary build.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
data=${DATA:-$root/../shared/data}
jobs=${JOBS:-2}
commit=$(git rev-parse HEAD)
tmp=$(mktemp -d)
if [[ "${KEEP_BUILD:-0}" != 1 ]]; then trap 'rm -rf "$tmp"' EXIT; fi
echo "evaluate.sh: clean build of $commit in $tmp" >&2
mkdir -p "$tmp/charanim"
git archive --format=tar HEAD | tar -x -C "$tmp/charanim"
# The source's ../shared/data is where the tools look by default; point it at the data.
ln -s "$(cd "$data/.." && pwd)" "$tmp/shared"
cmake -S "$tmp/charanim" -B "$tmp/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCHARANIM_BUILD_TESTS=OFF -DCHARANIM_BUILD_BENCHMARKS=OFF >/dev/null
start=$(date +%s)
ninja -C "$tmp/build" -j"$jobs" charanim_cli evaluate_extraction evaluate_faces evaluate >&2
build_s=$(( $(date +%s) - start ))
"$tmp/build/tools/evaluate" "$data" -o "$root/docs/evaluation.md" \
  --extraction-tool "$tmp/build/tools/evaluate_extraction" \
  --faces-tool "$tmp/build/tools/evaluate_faces" --commit "$commit" \
  --build "clean Release build of the committed tree, built in ${build_s} s with -j$jobs" "$@"
