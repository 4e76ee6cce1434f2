#!/usr/bin/env bash
# The README's demo command: set up, build, and analyse the PUMA 560 example.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/setup.sh
cmake --preset default >/dev/null
cmake --build --preset default --target mqrbf >/dev/null
build/bin/mqrbf analyze examples/puma560.yaml
