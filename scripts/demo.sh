#!/usr/bin/env bash
# The main job: install, build, and run `cryoatlas demo` on the built-in phantom.
# Usage: bash scripts/demo.sh [OUT]   (default OUT: out/)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/bin/cryoatlas demo "${1:-out}" --force
