#!/usr/bin/env bash
# Installs the Debian 12 packages SDF Displace needs, only those missing.
# Usage: scripts/install-deps.sh [--with-blender] [--with-bpy] [--with-valgrind] [--with-fuzz]
set -euo pipefail

packages=(cmake ninja-build g++ pkg-config
  libembree-dev libopenimageio-dev openimageio-tools libtinygltf-dev nlohmann-json3-dev
  libtbb-dev libcli11-dev libgtest-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
  clang)  # the MSL portability check (ctest core_compiles_as_msl) type-checks with clang++
for arg in "$@"; do
  case "$arg" in
    --with-blender) packages+=(blender xvfb xauth libgl1-mesa-dri) ;;  # Xvfb + llvmpipe: blender.viewport_gui
    # Blender 5 as a Python module (scripts/bpy-venv.sh): venv, and the X11 / GL client
    # libraries its wheel links (no display needed).
    --with-bpy) packages+=(python3-venv libgl1 libsm6 libice6 libx11-6 libxext6 libxfixes3 libxi6
                           libxkbcommon0 libxrender1 libxt6) ;;
    --with-valgrind) packages+=(valgrind) ;;  # the leak test (ctest -L leak)
    --with-fuzz) packages+=(clang libclang-rt-14-dev) ;;
    *) echo "install-deps.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "Installing: ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
