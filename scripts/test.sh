#!/usr/bin/env bash
# The README's test command: set up, configure, build, and run every test through ctest,
# then the host code's tests again under ASan and UBSan (the debug preset).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/setup.sh
cmake --preset default
cmake --build --preset default
ctest --preset default

cmake --preset debug
cmake --build --preset debug
ctest --preset debug
