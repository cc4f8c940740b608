#!/usr/bin/env bash
# Installs what nonholo needs to build, test and serve, from Debian 12 packages and npm.
# Idempotent and quiet when nothing is missing. Needs root (or sudo) only when something is missing.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/.." && pwd)"

# NLopt tunes gains; clang-14 with its runtime (libFuzzer, ASan, UBSan) builds the fuzz targets
# of tests/fuzz (without it the fuzz tests are skipped); Slurm and MUNGE give the tests a real
# single-node cluster; PyYAML checks the Kubernetes manifest.
packages=(build-essential cmake pkg-config git curl ca-certificates jq sqlite3
  libeigen3-dev libboost-dev libcpp-httplib-dev nlohmann-json3-dev libsqlite3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libnlopt-cxx-dev nodejs chromium fonts-liberation wrk
  clang-14 libclang-rt-14-dev slurmctld slurmd slurm-client munge python3 python3-yaml)
command -v npm >/dev/null 2>&1 || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "nonholo: installing Debian packages: ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

node_major="$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)"
if [ "$node_major" -lt 20 ]; then
  echo "nonholo: warning: Node.js $(node --version 2>/dev/null) is older than 20; the browser and" \
    "OpenAPI tests need Node.js 20 or newer" >&2
fi

# Front-end packages (uPlot, playwright-core for the browser tests; for the API tests @redocly/cli
# to lint the OpenAPI document, @stoplight/prism-cli and ajv to check every answer against it,
# openapi-typescript and typescript to compile a client from it), pinned by package-lock.json.
for dir in "$top/web" "$top/tests/web" "$top/tests/api"; do
  if [ -f "$dir/package.json" ] && { [ ! -d "$dir/node_modules" ] || [ "$dir/package-lock.json" -nt "$dir/node_modules" ]; }; then
    echo "nonholo: installing npm packages in ${dir#"$top"/}" >&2
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null && touch node_modules)
  fi
done
