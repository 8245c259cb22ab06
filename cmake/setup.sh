#!/usr/bin/env bash
# Installs every Debian 12 package vdtm needs to build, test and run. Skips what is installed.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  clang libclang-rt-14-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-dev libceres-dev libeigen3-dev
  libopenimageio-dev openimageio-tools libimath-dev
  libglm-dev libcli11-dev nlohmann-json3-dev libtbb-dev libxxhash-dev libmeshoptimizer-dev libfmt-dev
  colmap sqlite3 ffmpeg parallel bc gnuplot-nox chromium
  slurm-wlm munge iproute2
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages are installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update
"${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
