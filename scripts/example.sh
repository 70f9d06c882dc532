#!/usr/bin/env bash
# README command 1: install, build, and animate the bundled example picture into out/.
# The example is a drawn cartoon (examples/cartoon_*.mvg), drawn by ImageMagick at build time.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
build/charanim animate build/example/cartoon.png -o out/cartoon.gif --report out/cartoon.json
echo "wrote out/cartoon.gif (report: out/cartoon.json)"
