#!/usr/bin/env bash
# Checks the vcan VM harness itself (ctest: vcan_vm_harness): the guest's exit status
# is the runner's, the guest sees this host's tree and vcan0, what it writes stays in
# the guest, and a VM that reports no status fails the run instead of passing it.
set -euo pipefail

runner=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/run-in-vcan-vm.sh
source_tree=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
probe=$(mktemp -u "${TMPDIR:-/tmp}/mqrbf-vm-probe.XXXXXX")
failures=0
check() {  # check <description> <expected status> <command…>
  local description=$1 expected=$2 status=0
  shift 2
  "$@" || status=$?
  if [ "$status" -eq "$expected" ]; then
    echo "selftest: ok: $description"
  else
    echo "selftest: FAILED: $description: exit status $status, expected $expected" >&2
    failures=$((failures + 1))
  fi
}

export MQRBF_VCAN_MODE=vm
check "the guest's exit status comes out, with the host tree and vcan0 visible" 7 \
  "$runner" sh -c "test -f '$source_tree/CMakeLists.txt' && ip -details link show vcan0 | grep -q 'mtu 72' &&
                   touch '$probe' && exit 7"
if [ -e "$probe" ]; then
  echo "selftest: FAILED: a file the guest wrote appeared on the host: $probe" >&2
  rm -f "$probe"
  failures=$((failures + 1))
fi
check "a VM that reports no status in time fails with 125" 125 env MQRBF_VM_TIMEOUT=1 "$runner" true

[ "$failures" -eq 0 ]
