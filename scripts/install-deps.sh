#!/usr/bin/env bash
# Installs the Debian 12 packages that cryoatlas needs to build, test and benchmark (chromium,
# nodejs and npm run the browser tests of the workbench; nothing of them is needed at run time).
# Idempotent: when every package is already present it does nothing (no apt-get update).
set -euo pipefail

packages=(
    build-essential cmake ninja-build pkg-config git ca-certificates
    libopenvdb-dev libboost-iostreams-dev libtbb-dev libblosc-dev zlib1g-dev libzstd-dev
    libopenimageio-dev openimageio-tools
    libglm-dev libeigen3-dev
    libsqlite3-dev nlohmann-json3-dev libvalijson-dev libcli11-dev libssl-dev
    libgtest-dev libgmock-dev
    libtinygltf-dev
    libinsighttoolkit5-dev
    libcpp-httplib-dev
    libembree-dev
    libopenmpi-dev openmpi-bin
    jq
    chromium
)
# Node.js and npm for the browser tests: Debian's, unless a node and an npm are already there
# (NodeSource's nodejs ships npm and conflicts with Debian's npm package).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if [ ${#missing[@]} -eq 0 ]; then
    echo "install-deps: all ${#packages[@]} packages present" >&2
    exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
if [ "$(id -u)" -ne 0 ]; then
    echo "install-deps: error: need root to install packages (run as root or with sudo)" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done" >&2
