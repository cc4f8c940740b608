#!/usr/bin/env bash
# The test command: installs what is missing, builds (with clang++-14 also the fuzz targets of
# tests/fuzz), and runs every test through CTest: engine and server GoogleTest binaries, curl
# API tests (their answers checked against the OpenAPI document), browser tests, and a short
# run of each fuzz target (fuzz.*; reported as skipped without clang++-14).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$top/server/build.sh"
cd "$top/build"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
