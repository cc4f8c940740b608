#!/usr/bin/env bash
# The main command: installs what is missing, builds, and starts nonholo's dashboard and API.
# Extra arguments go to `nonholo serve` (see `build/nonholo serve --help`).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$top/server/build.sh"
cd "$top"
exec "$top/build/nonholo" serve "$@"
