#!/usr/bin/env bash
# The README's demo command: set up, build, plan the PUMA 560 example, export it, and
# run it on the controller loop against six simulated drives over vcan.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/setup.sh
cmake --preset default >/dev/null
cmake --build --preset default --target mqrbf >/dev/null

# The controller on (virtual) CAN: plan, export a float blob, and run it on six
# simulated drives over vcan0 (inside the small VM where this kernel has no CAN). The
# run summary ends with each joint's tracking error as the drives' TPDO1 report it.
demo=$(mktemp -d "${TMPDIR:-/tmp}/mqrbf-demo.XXXXXX")
trap 'rm -rf "$demo"' EXIT
build/bin/mqrbf plan examples/puma560.yaml --total-time 9.0971 -o "$demo/puma.plan.json"
build/bin/mqrbf export "$demo/puma.plan.json" --format blob --scalar float -o "$demo/puma.mqt"
scripts/run-in-vcan-vm.sh bash -c '
  build/bin/mqrbf drive-sim --iface vcan0 --nodes 1-6 >/dev/null 2>&1 &
  sleep 1
  build/bin/mqrbf run "$0" --iface vcan0 --profile fd --period 1ms
  status=$?
  wait
  exit $status' "$demo/puma.mqt"
