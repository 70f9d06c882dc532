#!/usr/bin/env bash
# README command 1: install, build, and animate the bundled example picture into out/.
# The example is ImageMagick's built-in wizard: drawing, derived at build time.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
build/charanim animate build/example/wizard.png -o out/wizard.gif --report out/wizard.json
echo "wrote out/wizard.gif (report: out/wizard.json)"
