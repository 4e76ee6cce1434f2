#!/usr/bin/env python3
"""Checks one `mqrbf run` + `mqrbf drive-sim` session on vcan0 against independent truth.

Written from docs/can-protocol.md alone: it decodes the candump capture itself and does
not use the project's decoder. The reference setpoints are `mqrbf sample` of the plan
(the planner's double evaluation), scaled and rounded to drive counts here.
"""
import argparse
import csv
import re
import struct
import sys

failures = []
FD_SETPOINT = struct.Struct("<4i")


def fail(message):
    failures.append(message)
    if len(failures) <= 20:
        print("FAIL: " + message, file=sys.stderr)


def counts(x, scale):
    y = x * scale
    return int(y + 0.5) if y >= 0 else -int(-y + 0.5)


def read_task(path):
    """Final waypoint and limits from the task YAML (the few lines this needs)."""
    text = open(path).read()
    rows = re.findall(r"^\s*-\s*\[([^\]]*)\]", text, re.M)
    final = [float(x) for x in rows[-1].split(",")]
    limits = {}
    for kind in ("velocity", "acceleration", "jerk"):
        m = re.search(r"^\s*" + kind + r":\s*\[([^\]]*)\]", text, re.M)
        limits[kind] = [float(x) for x in m.group(1).split(",")]
    return final, limits


def read_reference(path, joints):
    ref = []
    with open(path) as f:
        reader = csv.reader(f)
        next(reader)
        for row in reader:
            values = [float(x) for x in row[1:]]
            ref.append([values[4 * j:4 * j + 4] for j in range(joints)])
    return ref


def read_sim(path):
    """sim.csv: node,sync,counter,frames,position,velocity,acceleration,jerk,actual as ints."""
    with open(path) as f:
        next(f)
        return [[int(x) for x in line.split(",")] for line in f]


def read_run_summary(path):
    text = open(path).read()
    summary = {"text": text}
    m = re.search(r"^ticks: (\d+), late ticks: (\d+).*worst lateness: ([0-9.]+ \w+)", text, re.M)
    if m:
        summary["ticks"], summary["late"], summary["worst"] = int(m.group(1)), int(m.group(2)), m.group(3)
    m = re.search(r"^state: (\S+)", text, re.M)
    summary["state"] = m.group(1) if m else None
    m = re.search(r"^bus load: ([0-9.]+) %", text, re.M)
    summary["load"] = float(m.group(1)) if m else None
    m = re.search(r"SYNC failures (\d+), send failures (\d+), back-offs (\d+), queue full (\d+)", text)
    if m:
        summary["sync_failures"], summary["send_failures"], summary["backoffs"], summary["queue_full"] = (
            int(g) for g in m.groups())
    return summary


def check_setpoints(sim_rows, ref, final, scale, ticks, joints, zero_feedforward, tolerance):
    """Every decoded setpoint against the reference at its tick, within `tolerance` counts.

    Float: within one count of the rounded reference, |decoded − x·scale| ≤ 1.5.
    """
    last_tick = len(ref) - 1
    by_node = {}
    for r in sim_rows:
        by_node.setdefault(r[0], []).append(r)
    for node in range(1, joints + 1):
        rows = by_node.get(node, [])
        if len(rows) != ticks:
            fail(f"node {node}: decoded {len(rows)} setpoints, the loop ran {ticks} ticks")
        held = [final[node - 1] * scale, 0.0, 0.0, 0.0]
        for k, r in enumerate(rows):
            sync = r[1]
            if sync != k or r[2] != sync % 240 + 1:
                fail(f"node {node}: row {k} has SYNC {sync} counter {r[2]}: a SYNC was missed")
                break
            want = [x * scale for x in ref[sync][node - 1]] if sync <= last_tick else held
            if zero_feedforward:
                want = want[:2] + [0.0, 0.0]
            if any(abs(r[4 + i] - want[i]) > tolerance for i in range(4)):
                fail(f"node {node} tick {sync}: decoded {r[4:8]}, reference {want}")
        if rows and rows[-1][4] != counts(final[node - 1], scale):
            fail(f"node {node}: ends at {rows[-1][4]} counts, final waypoint {final[node - 1]}")


def parse_candump(path):
    """candump -L lines: (time) iface ID#DATA (classic) or ID##F DATA (FD, F = flags)."""
    frames = []
    for line in open(path):
        parts = line.split()
        if len(parts) != 3:
            continue
        ident, _, data = parts[2].partition("#")
        fd = data.startswith("#")
        flags = int(data[1], 16) if fd else 0
        payload = bytes.fromhex(data[2:] if fd else data)
        frames.append((int(ident, 16), fd, flags, payload))
    return frames


def check_capture(frames, profile, joints, sim_rows, ticks, sync_failures=0, log_first=5):
    """IDs, lengths and payloads as docs/can-protocol.md lays them out.

    Tick k's SYNC carries k % 240 + 1; a SYNC the bus refused leaves a gap in the
    counters, and the gaps must add up to the SYNC failures the run reports. Returns
    the SYNCs seen, the setpoint frames decoded and {(node, tick): setpoint} by the
    controller's tick (a gap of 240 SYNCs or more would be misread; the caller
    compares the setpoints with the run's log, which would show it).
    """
    nodes = range(1, joints + 1)
    allowed = {0x000, 0x080} | {base + n for n in nodes for base in (0x180, 0x200, 0x300, 0x580, 0x600, 0x700)}
    decoded = {}  # (node, SYNC seen) -> [position, velocity, acceleration, jerk]
    by_tick = {}  # (node, controller tick) -> the same
    tick = -1
    loop_tick = -1
    skipped = 0
    syncs = 0
    nmt = []
    for ident, fd, flags, p in frames:
        if ident not in allowed:
            fail(f"unexpected identifier 0x{ident:03X}")
            continue
        if ident == 0x080:
            if fd or len(p) != 1 or not 1 <= p[0] <= 240:
                fail(f"SYNC {syncs}: {p.hex()}")
            else:
                gap = (p[0] - 1 - (loop_tick + 1)) % 240
                if gap and skipped + gap > sync_failures:
                    fail(f"SYNC {syncs}: counter {p[0]}, expected {(loop_tick + 1) % 240 + 1}")
                skipped += gap
                loop_tick += 1 + gap
            tick = syncs
            syncs += 1
        elif ident == 0x000:
            if fd or len(p) != 2 or p[0] not in (0x01, 0x02) or p[1] not in nodes:
                fail(f"NMT {p.hex()}")
            nmt.append((p[0], p[1], syncs))
        elif 0x201 <= ident <= 0x27F:
            node = ident - 0x200
            if profile == "fd":
                if not fd or flags & 1 != 1 or len(p) != 16:
                    fail(f"FD setpoint 0x{ident:03X}: fd={fd} flags={flags} len={len(p)}")
                    continue
                decoded[(node, tick)] = list(FD_SETPOINT.unpack(p))
                by_tick[(node, loop_tick)] = decoded[(node, tick)]
            else:
                if fd or len(p) != 8:
                    fail(f"RPDO1 0x{ident:03X}: fd={fd} len={len(p)}")
                    continue
                decoded[(node, tick)] = list(struct.unpack("<2i", p)) + [None, None]
                by_tick[(node, loop_tick)] = decoded[(node, tick)]
        elif 0x301 <= ident <= 0x37F:
            if profile != "cia402-ff" or fd or len(p) != 8:
                fail(f"RPDO2 0x{ident:03X} in profile {profile}")
        elif 0x181 <= ident <= 0x1FF:
            if fd or len(p) != 7:
                fail(f"TPDO1 0x{ident:03X} len {len(p)}")
            else:
                _, status, counter = struct.unpack("<iHB", p)
                if not 1 <= counter <= 240 or status & 0x7 != 0x7:
                    fail(f"TPDO1 0x{ident:03X}: status 0x{status:04X} counter {counter}")
        elif 0x701 <= ident <= 0x77F:
            if fd or len(p) != 1 or p[0] not in (0x00, 0x04, 0x05, 0x7F):
                fail(f"heartbeat 0x{ident:03X}: {p.hex()}")
        elif 0x601 <= ident <= 0x67F:
            if p != bytes([0x2F, 0x00, 0x18, 0x02, p[4], 0, 0, 0]) or not 1 <= p[4] <= 240:
                fail(f"SDO request 0x{ident:03X}: {p.hex()}")
        elif 0x581 <= ident <= 0x5FF:
            if p != bytes([0x60, 0x00, 0x18, 0x02, 0, 0, 0, 0]):
                fail(f"SDO response 0x{ident:03X}: {p.hex()}")
    if syncs != ticks - sync_failures or skipped != sync_failures:
        fail(f"capture has {syncs} SYNCs ({skipped} missing), the loop ran {ticks} ticks with "
             f"{sync_failures} SYNC failures")
    starts = [n for c, n, s in nmt if c == 0x01 and s == 0]
    stops = [n for c, n, s in nmt if c == 0x02 and s == syncs]
    if sorted(starts) != list(nodes) or sorted(stops) != list(nodes):
        fail(f"NMT start before the first SYNC {starts}, stop after the last {stops}")
    # What the drives decoded is what was on the wire, tick by tick.
    mismatches = 0
    for r in sim_rows:
        key = (r[0], r[1])
        wire = decoded.get(key)
        got = r[4:8]
        if wire is None or any(w is not None and w != g for w, g in zip(wire, got)):
            mismatches += 1
            if mismatches <= log_first:
                fail(f"node {key[0]} tick {key[1]}: on the wire {wire}, drive decoded {got}")
    if mismatches:
        fail(f"{mismatches} setpoints differ between the capture and the drives")
    return syncs, len(decoded), by_tick


def check_stop(run_rows, limits, scale, period_s, joints):
    """Every setpoint sent from the stop on is within the joint's limits and continuous.

    The ramp continues from the tick before it unless that tick did not go out in full
    (sent 0): then each drive's ramp starts from what that drive got, which only the
    capture shows (check_wire).
    """
    stop = next((i for i, r in enumerate(run_rows) if r["state"] == "stopping"), None)
    if stop is None:
        fail("no tick was sent in state stopping")
        return None
    for i in range(max(stop, 1), len(run_rows)):
        now, before = run_rows[i], run_rows[i - 1]
        for j in range(1, joints + 1):
            v, a, jk = (int(now[f"{q}{j}"]) for q in ("velocity", "acceleration", "jerk"))
            vmax, amax, jmax = (limits[k][j - 1] * scale for k in ("velocity", "acceleration", "jerk"))
            if abs(v) > vmax + 1 or abs(a) > amax + 1 or abs(jk) > jmax + 1:
                fail(f"tick {now['tick']} joint {j}: v {v} a {a} j {jk} counts beyond the limits")
            if i == stop and before["sent"] != "1":
                continue
            dv = abs(v - int(before[f"velocity{j}"]))
            da = abs(a - int(before[f"acceleration{j}"]))
            if dv > amax * period_s + 2 or da > jmax * period_s + 2:
                fail(f"tick {now['tick']} joint {j}: jump dv {dv} da {da} counts")
    last = run_rows[-1]
    for j in range(1, joints + 1):
        if int(last[f"velocity{j}"]) != 0 or int(last[f"acceleration{j}"]) != 0:
            fail(f"joint {j} not at rest at the end of the stop")
    return int(run_rows[stop]["tick"])


def check_wire(by_tick, run_rows, limits, scale, period_s, joints, stop):
    """What reached the drives (fd profile), against the limits, whatever the bus dropped.

    Every setpoint on the wire is one the loop computed for that tick (run.csv) and is
    within |v| ≤ V, |a| ≤ A, |j| ≤ J (+1 count of rounding). Between two setpoints a
    drive received, however many ticks apart, position, velocity and acceleration
    change no more than the limits allow over that time: a dropped tick never makes
    a step. The last setpoint each drive received is at rest.
    """
    logged = {int(r["tick"]): r for r in run_rows}
    peaks = [[0.0, 0.0, 0.0] for _ in range(joints)]
    gap = (0, 0, 0, 0)  # the longest run of ticks a drive did not receive: ticks, node, from, position step
    for j in range(1, joints + 1):
        vmax, amax, jmax = (limits[k][j - 1] * scale for k in ("velocity", "acceleration", "jerk"))
        ticks = sorted(t for n, t in by_tick if n == j)
        if not ticks:
            fail(f"node {j}: no setpoint on the wire")
            continue
        before = None
        for t in ticks:
            q, v, a, jk = by_tick[(j, t)]
            row = logged.get(t)
            if row is None or [int(row[f"{x}{j}"]) for x in ("position", "velocity", "acceleration", "jerk")] != [
                    q, v, a, jk]:
                fail(f"node {j} tick {t}: on the wire {[q, v, a, jk]}, not what the loop computed for that tick")
            if abs(v) > vmax + 1 or abs(a) > amax + 1 or abs(jk) > jmax + 1:
                fail(f"node {j} tick {t}: v {v} a {a} j {jk} counts beyond the limits")
            if stop is not None and t >= stop:
                peaks[j - 1] = [max(p, abs(x) / scale) for p, x in zip(peaks[j - 1], (v, a, jk))]
            if before is not None:
                dt = (t - before[0]) * period_s
                dq, dv, da = abs(q - before[1]), abs(v - before[2]), abs(a - before[3])
                if dq > vmax * dt + 2 or dv > amax * dt + 2 or da > jmax * dt + 2:
                    fail(f"node {j} ticks {before[0]}-{t}: dq {dq} dv {dv} da {da} counts in {dt:g} s")
                if t - before[0] > gap[0]:
                    gap = (t - before[0], j, before[0], dq)
            before = (t, q, v, a)
        if by_tick[(j, ticks[-1])][1:] != [0, 0, 0]:
            fail(f"node {j}: the last setpoint it received, tick {ticks[-1]}, is not at rest")
    return peaks, gap


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", required=True)
    ap.add_argument("--reference")
    ap.add_argument("--sim")
    ap.add_argument("--run-summary", required=True)
    ap.add_argument("--run-log")
    ap.add_argument("--candump")
    ap.add_argument("--profile", default="fd")
    ap.add_argument("--scale", type=float, default=1000.0)
    ap.add_argument("--period-ms", type=float, default=1.0)
    ap.add_argument("--joints", type=int, default=6)
    ap.add_argument("--zero-feedforward", action="store_true", help="cia402: RPDO1 only, no a and j")
    ap.add_argument("--expect", choices=("finished", "stop"), default="finished")
    ap.add_argument("--fraction-bits", type=int,
                    help="a fixed-point blob with F fraction bits: within 0.5 + scale * 4096 * 2^-F counts "
                         "(rounding, and 4096 ulp of evaluation error; mqrbf verify measures about 1000)")
    args = ap.parse_args()

    final, limits = read_task(args.task)
    summary = read_run_summary(args.run_summary)
    print(summary["text"], end="")
    ticks = summary.get("ticks")
    if ticks is None:
        fail("no summary from mqrbf run")
        return 1
    sim_rows = read_sim(args.sim) if args.sim else []
    if args.expect == "finished":
        if summary["state"] != "finished":
            fail(f"run ended in state {summary['state']}")
        ref = read_reference(args.reference, args.joints)
        tolerance = 1.5 if args.fraction_bits is None else 0.5 + args.scale * 4096 * 2.0 ** -args.fraction_bits
        check_setpoints(sim_rows, ref, final, args.scale, ticks, args.joints, args.zero_feedforward, tolerance)
    else:
        run_rows = list(csv.DictReader(open(args.run_log)))
        stop = check_stop(run_rows, limits, args.scale, args.period_ms / 1000, args.joints)
        print(f"check: controlled stop from tick {stop}, {len(run_rows) - (stop or 0)} ramp ticks within the limits")
    if args.candump:
        syncs, setpoints, by_tick = check_capture(parse_candump(args.candump), args.profile, args.joints, sim_rows,
                                                  ticks, summary.get("sync_failures", 0))
        print(f"check: candump: {syncs} SYNCs, {setpoints} setpoint frames decoded independently")
        if args.expect == "stop" and args.profile == "fd":
            peaks, gap = check_wire(by_tick, run_rows, limits, args.scale, args.period_ms / 1000, args.joints, stop)
            ramp = len({t for _, t in by_tick if stop is not None and t >= stop})
            print(f"check: wire: {ramp} ramp ticks reached the drives; peak |v|, |a|, |j| from the stop on "
                  "(limit), plan units: " + ", ".join(
                      f"q{j + 1} {p[0]:.2f} ({limits['velocity'][j]:g}) {p[1]:.2f} ({limits['acceleration'][j]:g}) "
                      f"{p[2]:.2f} ({limits['jerk'][j]:g})" for j, p in enumerate(peaks)))
            print(f"check: wire: longest gap {gap[0]} ticks (node {gap[1]}, from tick {gap[2]}): a position step of "
                  f"{gap[3] / args.scale:.3f} plan units between two setpoints it received")
    print(f"check: {len(sim_rows)} decoded setpoints, {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
