#!/usr/bin/env bash
# The test command: installs what is missing, builds, and runs every test through CTest
# (engine and server GoogleTest binaries, curl API tests, browser tests).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$top/server/build.sh"
cd "$top/build"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
