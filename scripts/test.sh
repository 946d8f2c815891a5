#!/usr/bin/env bash
# Runs the whole test suite (unit tests and end-to-end tests) with ctest.
# Needs a build from scripts/setup.sh. Offline; generates its own data.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [[ ! -x "$root/build/colmap" ]]; then
  echo "error: $root/build/colmap missing; run scripts/setup.sh first" >&2
  exit 1
fi
cd "$root/build"
ctest --output-on-failure -j"${JOBS:-1}" "$@"
