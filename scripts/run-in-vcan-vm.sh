#!/usr/bin/env bash
# Runs a command where SocketCAN's vcan0 exists, and exits with the command's status.
#
#   scripts/run-in-vcan-vm.sh <command> [args…]
#
# On a kernel with vcan (vcan0 exists, or can be created here) the command runs
# directly. Otherwise it runs inside a small VM (scripts/vm/): Debian's kernel under
# qemu, the host's root over 9p with a throw-away overlay, vcan0 created at boot with
# the CAN FD MTU. The command runs in the current directory with the same PATH and
# MQRBF_*/GTEST_*/CTEST_* environment. A VM that does not boot, or that does not
# report the command's status before the timeout, fails loudly: exit 125.
#
# MQRBF_VCAN_MODE=auto|direct|vm  (default auto) forces one way.
# MQRBF_VM_TIMEOUT=<seconds>       (default 420) limit for the whole VM run.
# MQRBF_VM_ACCEL=tcg|kvm           (default tcg) qemu accelerator.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mode=${MQRBF_VCAN_MODE:-auto}
timeout_s=${MQRBF_VM_TIMEOUT:-420}
accel=${MQRBF_VM_ACCEL:-tcg}

die() { echo "run-in-vcan-vm: $*" >&2; exit 125; }

[ $# -gt 0 ] || die "usage: run-in-vcan-vm.sh <command> [args…]"

# The tests create interfaces of their own (a classic-only vcan, a shaped one) and need
# vcan0 up with the CAN FD MTU: running directly needs a kernel with vcan and the
# privilege to add links. Anything less goes to the VM.
try_host_vcan() {
  command -v ip >/dev/null || return 1
  modprobe vcan 2>/dev/null || true
  ip link add dev vcanprobe type vcan 2>/dev/null || return 1
  ip link del dev vcanprobe
  if ! ip link show vcan0 >/dev/null 2>&1; then
    ip link add dev vcan0 type vcan || return 1
  fi
  ip link set vcan0 down && ip link set vcan0 mtu 72 && ip link set vcan0 up
}

case $mode in
  direct)
    try_host_vcan || die "MQRBF_VCAN_MODE=direct, but this host has no vcan0 and cannot create one"
    exec "$@" ;;
  auto)
    if try_host_vcan; then
      echo "run-in-vcan-vm: this kernel has vcan0; running directly" >&2
      exec "$@"
    fi ;;
  vm) ;;
  *) die "MQRBF_VCAN_MODE must be auto, direct or vm, not '$mode'" ;;
esac

command -v qemu-system-x86_64 >/dev/null || die "qemu-system-x86_64 not found (scripts/setup.sh installs qemu-system-x86)"
vm_dir=$("$here/vm/prepare.sh") || die "preparing the VM failed"

results=$(mktemp -d "${TMPDIR:-/tmp}/mqrbf-vm.XXXXXX")
qemu_pid=
# shellcheck disable=SC2317  # run by the EXIT trap
cleanup() {
  if [ -n "$qemu_pid" ]; then
    kill "$qemu_pid" 2>/dev/null || true
  fi
  rm -rf "$results"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# The guest runs this with bash in the host tree (overlaid), from the same directory.
{
  echo "cd $(printf '%q' "$PWD") || exit 125"
  for name in $(compgen -e | grep -E '^(PATH|HOME|LANG|LC_[A-Z]+|TERM|TZ|MQRBF_.*|GTEST_.*|CTEST_.*)$' || true); do
    echo "export $name=$(printf '%q' "${!name}")"
  done
  printf 'exec'
  printf ' %q' "$@"
  printf '\n'
} > "$results/command.sh"

started=$(date +%s%N)
# Console to our stdout; stdin detached so that qemu never puts a terminal in raw mode.
timeout -k 5 "$timeout_s" qemu-system-x86_64 \
  -accel "$accel" -m 2048 -smp 2 \
  -nographic -no-reboot -nic none -monitor none -serial stdio \
  -bios qboot.rom -kernel "$vm_dir/vmlinuz" -initrd "$vm_dir/initrd.gz" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1" \
  -virtfs "local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap" \
  -virtfs "local,path=$results,mount_tag=out,security_model=none" \
  </dev/null &
qemu_pid=$!
qemu_status=0
wait "$qemu_pid" || qemu_status=$?
qemu_pid=
elapsed_ms=$(( ($(date +%s%N) - started) / 1000000 ))

if [ -f "$results/setup-error" ]; then
  die "the VM failed to set up: $(cat "$results/setup-error")"
fi
if [ ! -f "$results/status" ]; then
  if [ "$qemu_status" -eq 124 ] || [ "$qemu_status" -eq 137 ]; then
    die "no exit status from the VM within ${timeout_s} s (MQRBF_VM_TIMEOUT); the console is above"
  fi
  die "the VM stopped (qemu exit $qemu_status) without reporting the command's exit status; the console is above"
fi
status=$(cat "$results/status")
echo "run-in-vcan-vm: command exited with status $status; VM run $((elapsed_ms / 1000)).$(printf '%03d' $((elapsed_ms % 1000))) s" >&2
exit "$status"
