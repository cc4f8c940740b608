#!/usr/bin/env bash
# Installs what is missing, then configures and builds nonholo into build/ (Release).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$top/server/install_deps.sh"
jobs="$(nproc 2>/dev/null || echo 2)"
if [ ! -f "$top/build/CMakeCache.txt" ]; then
  cmake -S "$top" -B "$top/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build "$top/build" -j "$jobs"
