#!/usr/bin/env bash
# Installs everything Penumbra builds, tests and renders with, from Debian 12's packages (as root).
set -euo pipefail
packages=(
  cmake ninja-build g++ clang libclang-rt-14-dev
  libembree-dev libopenexr-dev libopenimageio-dev openimageio-tools libopencv-core-dev
  libtinyobjloader-dev libglm-dev libtbb-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  libgtest-dev libtinygltf-dev
  python3 python3-numpy python3-matplotlib python3-openimageio
  povray blender xvfb xauth parallel
)
missing=()
for p in "${packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if ((${#missing[@]})); then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update
  apt-get install -y --no-install-recommends "${missing[@]}"
fi
