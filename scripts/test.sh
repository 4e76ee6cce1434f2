#!/usr/bin/env bash
# The README's test command: set up, configure, build, and run every test through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/setup.sh
cmake --preset default
cmake --build --preset default
ctest --preset default
