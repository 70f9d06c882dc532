#!/usr/bin/env bash
# Installs every Debian package charanim's build, tests and benchmarks need (idempotent: only
# what is missing), then configures and builds in Release into build/.
# Usage: scripts/setup.sh [--no-build]
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libopencv-dev libopencv-contrib-dev opencv-data libmaxflow-dev
  libeigen3-dev libceres-dev
  libcli11-dev nlohmann-json3-dev
  libgif-dev libimagequant-dev libwebp-dev libpng-dev libjpeg-dev zlib1g-dev
  liblcms2-dev libheif-dev libheif-examples libtiff-dev  # ICC → sRGB, HEIC / AVIF input; heif-enc and libtiff for the tests
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev ffmpeg
  libdlib-dev libdlib-data  # faces: HOG detector and the 68-point shape predictor
  libgtest-dev libgmock-dev libbenchmark-dev
  imagemagick time
  libcpp-httplib-dev chromium chromium-driver python3-selenium  # charanim studio: its HTTP server; its real-browser test
  clang libclang-rt-14-dev llvm  # sanitizer and fuzz builds: clang, libFuzzer + ASan/UBSan runtimes, llvm-symbolizer
  pybind11-dev python3-dev python3-numpy python3-pytest python3-opencv  # the Python module, its pytest suite, cv2 for examples/python
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
  "${sudo_cmd[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present" >&2
fi

if [ "${1:-}" = "--no-build" ]; then exit 0; fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build --parallel "$(nproc)"
echo "setup: built build/charanim" >&2
