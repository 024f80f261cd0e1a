#!/usr/bin/env bash
# Installs every Debian 12 package rgbdcal needs to build, test, benchmark and fuzz.
# Idempotent: does nothing when all packages are present; runs `apt-get update` only when one is missing.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake make ninja-build pkg-config git python3 clang clang-format libclang-rt-14-dev
  # core maths and optimisation
  libeigen3-dev libceres-dev
  # vision
  libopencv-dev libopencv-contrib-dev libopen3d-dev
  # RealSense and ROS camera-driver bags (ROS bag storage, and for ROS 2 MCAP with zstd and LZ4
  # chunks, SQLite) and the message headers they need
  librosbag-storage-dev libroslz4-dev liblz4-dev libzstd-dev zlib1g-dev libsqlite3-dev libsensor-msgs-dev libgeometry-msgs-dev libstd-msgs-dev
  libdiagnostic-msgs-dev libtf2-msgs-dev librcpputils-dev librcutils-dev libament-index-cpp-dev
  # configuration, output, CLI, threads
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev libtbb-dev libxxhash-dev
  # compiler cache (build trees with the same flags share objects)
  ccache
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # the HTML report's 3-D viewer (three.js, embedded into report.html) and its headless browser test
  libjs-three chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
