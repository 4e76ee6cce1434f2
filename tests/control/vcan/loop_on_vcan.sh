#!/usr/bin/env bash
# One integration case of the control loop on vcan0 (label vcan; run inside the VM by
# the vcan_suite test): plans and exports the PUMA example, starts `mqrbf drive-sim`
# and `mqrbf run` on vcan0, captures the bus with candump, and checks the result with
# check_run.py (an independent decoder written from docs/can-protocol.md).
#
#   loop_on_vcan.sh MQRBF SOURCE_DIR CASE
#   CASE: fd (1 kHz, CAN FD, capture checked), cia402 (classic RPDO1 at 2 ms, a
#         fixed-point q10.21 blob),
#         heartbeat-stop (node 3 stops its heartbeat: controlled stop, exit 3),
#         backpressure (vcan0's transmit queue overflows: controlled stop, exit 3),
#         bad-crc (a corrupted blob: exit 2, nothing on the bus)
set -euo pipefail

mqrbf=$1
src=$2
case_name=$3
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# Debian's interpreter (scripts/setup.sh): a version manager's shim costs seconds per
# start in the emulated guest.
python=/usr/bin/python3
[ -x "$python" ] || python=$(command -v python3)
work=$(mktemp -d "${TMPDIR:-/tmp}/mqrbf-loop.XXXXXX")
pids=()
shaped=0  # set while the backpressure case may have a qdisc on vcan0
# Room for the burst of ticks a late controller sends (it never skips one; under
# emulation the loop can stall for a few hundred ms): in the receivers' socket buffers,
# and in the kernel's backlog, where vcan's echo of a frame waits for the receive
# softirq and is dropped, unseen by the sender, beyond netdev_max_backlog (1000).
restore=()
raise_sysctl() {  # file, minimum
  if [ -w "$1" ] && [ "$(cat "$1")" -lt "$2" ]; then
    restore+=("$(cat "$1") $1")
    echo "$2" > "$1"
  fi
}
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  # The cases share vcan0: never leave it shaped for the next one.
  [ "$shaped" -eq 0 ] || tc qdisc del dev vcan0 root 2>/dev/null || true
  for entry in "${restore[@]}"; do echo "${entry% *}" > "${entry#* }"; done
  rm -rf "$work"
}
trap cleanup EXIT
raise_sysctl /proc/sys/net/core/rmem_max 16777216
raise_sysctl /proc/sys/net/core/netdev_max_backlog 100000

# Where the time goes, on stderr (the emulated guest is slow): "step: seconds".
started=$(date +%s%N)
step() { echo "loop_on_vcan $case_name: $1 at $(( ($(date +%s%N) - started) / 1000000 )) ms" >&2; }

task="$src/examples/puma560.yaml"
# The plan, blob and reference samples are the same for every case: made once per
# build of the tool and shared (the cases run one after the other in one guest).
cache="${TMPDIR:-/tmp}/mqrbf-vcan-puma.$(stat -c %Y "$mqrbf")"
if [ ! -f "$cache/done" ]; then
  mkdir -p "$cache"
  "$mqrbf" plan "$task" --total-time 9.0971 -o "$cache/puma.plan.json" 2>/dev/null
  "$mqrbf" export "$cache/puma.plan.json" --format blob --scalar float -o "$cache/puma.mqt" >/dev/null
  "$mqrbf" export "$cache/puma.plan.json" --format blob --scalar q10.21 -o "$cache/puma-q10.21.mqt" >/dev/null
  "$mqrbf" sample "$cache/puma.plan.json" --rate 1000 -o "$cache/ref-1000.csv"
  "$mqrbf" sample "$cache/puma.plan.json" --rate 500 -o "$cache/ref-500.csv"
  touch "$cache/done"
fi
cp "$cache/puma.plan.json" "$cache/puma.mqt" "$cache/puma-q10.21.mqt" "$work/"
step "planned, exported and sampled"

# The emulated guest stalls for up to half a second now and then (the worst lateness
# the runs report): a heartbeat timeout of 1 s keeps such a stall from passing for a
# lost drive. The default, 250 ms, is for real time.
timeout_flags=(--heartbeat-timeout 1s)

# Starts candump and the drives, waits until both are on the bus.
start_bus() {
  candump -L -r 16777216 vcan0 > "$work/candump.log" &
  pids+=($!)
  "$mqrbf" drive-sim --iface vcan0 --nodes 1-6 --log "$work/sim.csv" "$@" > "$work/sim.out" 2> "$work/sim.err" &
  sim_pid=$!
  pids+=("$sim_pid")
  for _ in $(seq 100); do
    grep -q "drive-sim: nodes" "$work/sim.err" 2>/dev/null && step "drives up" && return 0
    sleep 0.05
  done
  echo "drive-sim did not start: $(cat "$work/sim.err")" >&2
  return 1
}

# Waits for the drives to exit (they do on NMT stop) and for candump to flush.
finish_bus() {
  step "run done"
  wait "$sim_pid" || { echo "drive-sim failed: $(cat "$work/sim.err")" >&2; return 1; }
  cat "$work/sim.out"
  sleep 0.2
  kill "${pids[0]}" 2>/dev/null || true
  wait "${pids[0]}" 2>/dev/null || true
  step "drives and capture done"
}

run_status=0
case $case_name in
  fd)
    cp "$cache/ref-1000.csv" "$work/ref.csv"
    start_bus
    "$mqrbf" run "$work/puma.mqt" --iface vcan0 --profile fd --period 1ms "${timeout_flags[@]}" > "$work/run.out" || run_status=$?
    finish_bus
    [ "$run_status" -eq 0 ] || { cat "$work/run.out"; echo "mqrbf run exited $run_status" >&2; exit 1; }
    "$python" "$here/check_run.py" --task "$task" --reference "$work/ref.csv" --sim "$work/sim.csv" \
      --run-summary "$work/run.out" --candump "$work/candump.log" --profile fd ;;
  cia402)
    # The fixed-point run: the same loop with Evaluator<Fixed<int32_t, 21>> behind it,
    # within 0.5 count of rounding + 4096 ulp (2^-9 deg at 1000 counts/deg) of the plan.
    # A case of its own would cost another 9 s trajectory in the emulated guest.
    blob="$work/puma-q10.21.mqt"
    # 1 ms does not fit a 1 Mbit/s bus with classic frames (95.8 %): refused, with advice.
    if "$mqrbf" run "$blob" --iface vcan0 --profile cia402 --period 1ms 2> "$work/refused.err"; then
      echo "cia402 at 1 ms was not refused" >&2; exit 1
    fi
    grep -q -- "--budget: bus load 95.8 %.*would fit: --period 1.373ms" "$work/refused.err" ||
      { cat "$work/refused.err" >&2; exit 1; }
    cp "$cache/ref-500.csv" "$work/ref.csv"
    start_bus
    "$mqrbf" run "$blob" --iface vcan0 --profile cia402 --period 2ms "${timeout_flags[@]}" > "$work/run.out" || run_status=$?
    finish_bus
    [ "$run_status" -eq 0 ] || { cat "$work/run.out"; echo "mqrbf run exited $run_status" >&2; exit 1; }
    # RPDO1 carries position and velocity only: the drives decode zero feed-forward.
    "$python" "$here/check_run.py" --task "$task" --reference "$work/ref.csv" --sim "$work/sim.csv" \
      --run-summary "$work/run.out" --candump "$work/candump.log" --profile cia402 --period-ms 2 --zero-feedforward \
      --fraction-bits 21 ;;
  heartbeat-stop)
    start_bus --fault 3:heartbeat-stop@1000
    "$mqrbf" run "$work/puma.mqt" --iface vcan0 --profile fd --log "$work/run.csv" "${timeout_flags[@]}" > "$work/run.out" \
      2> "$work/run.err" || run_status=$?
    finish_bus
    cat "$work/run.err"
    [ "$run_status" -eq 3 ] || { cat "$work/run.out"; echo "expected exit 3 (stopped), got $run_status" >&2; exit 1; }
    grep -q "run stopped: heartbeat lost (node 3)" "$work/run.err"
    "$python" "$here/check_run.py" --task "$task" --sim "$work/sim.csv" --run-summary "$work/run.out" \
      --run-log "$work/run.csv" --candump "$work/candump.log" --expect stop ;;
  backpressure)
    # Real transmit back-pressure: a second into the trajectory a token bucket (as in the
    # HAL's ShapedVcan test) takes over vcan0's queue and its 1 KB limit overflows:
    # write() answers ENOBUFS, as a CAN controller's full queue does. At 10 kbit/s a
    # 72-byte frame needs 58 ms to drain, far beyond the HAL's 910 us back-off: a bus
    # that has stopped taking frames (no ACK, a babbling node), so a send is refused
    # and the loop stops. The bucket shapes drive-sim too, so it is lifted after 200 ms:
    # far within the heartbeat timeout (no other cause can win), within the ramp (the
    # NMT stop at its end gets out), and fewer ticks than the SYNC counter's 240, so a
    # drive can tell how long it heard nothing. No tiny SO_SNDBUF: vcan hands each frame
    # on at once, so a send buffer only fills behind a slow queue, which pushes back.
    # (At 1 Mbit/s, a slow bus rather than a blocked one, the back-off rides it out and
    # the run finishes.)
    start_bus
    shaped=1
    (
      # A second of trajectory, whatever the guest's speed: 1000 SYNCs in the capture.
      for _ in $(seq 600); do [ "$(grep -c " 080#" "$work/candump.log")" -lt 1000 ] || break; sleep 0.05; done
      tc qdisc add dev vcan0 root tbf rate 10kbit burst 256 limit 1024
      sleep 0.2
      tc -s qdisc show dev vcan0 > "$work/qdisc.txt"
      tc qdisc del dev vcan0 root
    ) &
    shaper=$!
    pids+=("$shaper")
    "$mqrbf" run "$work/puma.mqt" --iface vcan0 --profile fd --log "$work/run.csv" "${timeout_flags[@]}" > "$work/run.out" \
      2> "$work/run.err" || run_status=$?
    wait "$shaper" || { echo "shaping vcan0 failed" >&2; exit 1; }
    shaped=0
    finish_bus
    cat "$work/run.err"
    echo "qdisc: $(grep -o "Sent [0-9]* bytes [0-9]* pkt (dropped [0-9]*" "$work/qdisc.txt")"
    grep -q "dropped [1-9]" "$work/qdisc.txt" || { echo "the qdisc never refused a frame: no back-pressure" >&2; exit 1; }
    [ "$run_status" -eq 3 ] || { cat "$work/run.out"; echo "expected exit 3 (stopped), got $run_status" >&2; exit 1; }
    [ "$(wc -l < "$work/run.err")" -eq 1 ] || { echo "expected one line on stderr" >&2; exit 1; }
    grep -q "run stopped: send failed (transmit queue full); controlled stop from tick" "$work/run.err"
    "$python" "$here/check_run.py" --task "$task" --sim "$work/sim.csv" --run-summary "$work/run.out" \
      --run-log "$work/run.csv" --candump "$work/candump.log" --expect stop ;;
  bad-crc)
    cp "$work/puma.mqt" "$work/bad.mqt"
    printf '\xff' | dd of="$work/bad.mqt" bs=1 seek=200 conv=notrunc 2>/dev/null
    candump -L vcan0 > "$work/candump.log" &
    pids+=($!)
    sleep 0.2
    "$mqrbf" run "$work/bad.mqt" --iface vcan0 > "$work/run.out" 2> "$work/run.err" || run_status=$?
    sleep 0.2
    cat "$work/run.err"
    [ "$run_status" -eq 2 ] || { echo "expected exit 2, got $run_status" >&2; exit 1; }
    grep -q "bad.mqt: invalid blob: crc_mismatch" "$work/run.err"
    [ ! -s "$work/run.out" ] || { echo "bad input printed on stdout" >&2; exit 1; }
    [ ! -s "$work/candump.log" ] || { echo "frames on the bus:"; cat "$work/candump.log"; exit 1; } ;;
  *) echo "unknown case $case_name" >&2; exit 2 ;;
esac
step "checked"
