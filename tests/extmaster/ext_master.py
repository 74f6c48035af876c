#!/usr/bin/python3
"""An independent CANopen master for the bench's tests: python3-can on SocketCAN, none of the
project's code. It drives the nine emulated SGD7S drives of `rapr plant --clock sync|wall` over
three buses (nodes 1-3, 4-6, 7-9):

  NMT reset node -> the nine boot-ups -> SDO: identity 0x1018:1, mode 0x6060 = 10 (CST),
  SYNC period 0x1006, heartbeat 0x1017 off -> NMT start -> per cycle: SYNC, then RPDO1
  (classic profile: controlword 0x6040 + target torque 0x6071, 4 bytes) -> TPDO1 back
  (statusword, position, torque actual: 8 bytes) -> the CiA 402 walk to Operation enabled ->
  gravity-compensating torques for --hold-s -> quick stop (controlword 0x0002) -> NMT stop.

It checks that the platform holds (every joint within --hold-tol-counts of its position when the
torques started) and that every drive quick-stopped; it exits 0 only when everything held.
--torques: nine motor-side target torques, per mille of rated (0x6071), computed on the host.
"""
import argparse
import struct
import sys
import time

import can

SYNC = 0x080


def log(*a):
    print("ext_master:", *a, flush=True)


class Master:
    def __init__(self, channels, nodes_per_bus, timeout_s):
        self.buses = [can.Bus(interface="socketcan", channel=c, fd=True) for c in channels]
        self.per_bus = nodes_per_bus
        self.timeout = timeout_s
        self.emcy = []

    def bus_of(self, node):
        return self.buses[(node - 1) // self.per_bus]

    def send(self, bus, cob, data=b""):
        bus.send(can.Message(arbitration_id=cob, data=data, is_extended_id=False))

    def recv_until(self, bus, want, deadline):
        """Frames of `bus` until `want(msg)` is true; EMCYs are recorded. None on timeout."""
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            m = bus.recv(timeout=left)
            if m is None:
                return None
            if 0x081 <= m.arbitration_id <= 0x0FF and len(m.data) == 8:
                code = struct.unpack_from("<H", m.data)[0]
                self.emcy.append((m.arbitration_id - 0x80, code, m.data[2]))
            if want(m):
                return m

    def nmt(self, cmd, node=0):
        for b in self.buses:
            self.send(b, 0x000, bytes([cmd, node]))

    def sdo_upload(self, node, index, sub):
        b = self.bus_of(node)
        self.send(b, 0x600 + node, bytes([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0]))
        r = self.recv_until(b, lambda m: m.arbitration_id == 0x580 + node,
                            time.monotonic() + self.timeout)
        if r is None:
            raise RuntimeError(f"node {node}: no SDO answer for {index:04X}:{sub}")
        if r.data[0] == 0x80:
            raise RuntimeError(f"node {node}: SDO abort {struct.unpack_from('<I', r.data, 4)[0]:08X}")
        return struct.unpack_from("<I", r.data, 4)[0]

    def sdo_download(self, node, index, sub, value, size):
        b = self.bus_of(node)
        cmd = {1: 0x2F, 2: 0x2B, 4: 0x23}[size]
        d = bytes([cmd, index & 0xFF, index >> 8, sub]) + struct.pack("<I", value & 0xFFFFFFFF)
        self.send(b, 0x600 + node, d)
        r = self.recv_until(b, lambda m: m.arbitration_id == 0x580 + node,
                            time.monotonic() + self.timeout)
        if r is None or r.data[0] != 0x60:
            raise RuntimeError(f"node {node}: SDO download {index:04X}:{sub} failed: {r}")

    def cycle(self, nodes, commands):
        """SYNC and RPDO1 on every bus, then every node's TPDO1: {node: (sw, pos, torque)}."""
        for bi, b in enumerate(self.buses):
            self.send(b, SYNC)
            for n in nodes[bi * self.per_bus:(bi + 1) * self.per_bus]:
                cw, tq = commands[n]
                self.send(b, 0x200 + n, struct.pack("<Hh", cw, tq))
        fb = {}
        deadline = time.monotonic() + self.timeout
        for bi, b in enumerate(self.buses):
            mine = set(nodes[bi * self.per_bus:(bi + 1) * self.per_bus])

            def want(m):
                n = m.arbitration_id - 0x180
                if n in mine and len(m.data) == 8:
                    fb[n] = struct.unpack("<Hih", bytes(m.data))
                return mine <= fb.keys()

            if self.recv_until(b, want, deadline) is None:
                raise RuntimeError(f"no TPDO1 from nodes {sorted(mine - fb.keys())} "
                                   f"within {self.timeout} s")
        return fb


def walk(sw):
    """CiA 402: the controlword that moves a drive from its state towards Operation enabled."""
    if sw & 0x4F == 0x40:  # switch on disabled
        return 0x0006
    if sw & 0x6F == 0x21:  # ready to switch on
        return 0x0007
    if sw & 0x6F == 0x23:  # switched on
        return 0x000F
    if sw & 0x4F == 0x08:  # fault
        return 0x0080
    return 0x000F


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--channels", default="vcan0,vcan1,vcan2")
    ap.add_argument("--torques", required=True,
                    help="nine target torques, per mille of rated, comma-separated")
    ap.add_argument("--hold-s", type=float, default=2.0)
    ap.add_argument("--period-us", type=int, default=500)
    ap.add_argument("--sync-monitor-us", type=int, default=None,
                    help="0x1006 written to every drive (default: --period-us; 0 = no SYNC "
                         "monitoring, for a master slower than the wall clock)")
    ap.add_argument("--hold-tol-counts", type=int, default=1000,
                    help="largest encoder change (motor counts, 2^20 per turn) that still holds")
    ap.add_argument("--quick-stop-cycles", type=int, default=200)
    ap.add_argument("--timeout-s", type=float, default=10.0)
    ap.add_argument("--commands-out", help="write the torques sent per cycle (CSV)")
    a = ap.parse_args()
    torques = [int(x) for x in a.torques.split(",")]
    if len(torques) != 9:
        sys.exit("ext_master: --torques needs nine values")
    channels = a.channels.split(",")
    nodes = list(range(1, 10))
    m = Master(channels, 9 // len(channels), a.timeout_s)
    t0 = time.monotonic()

    # Boot: reset every node, wait for the nine boot-ups.
    m.nmt(0x81)
    booted = set()
    deadline = time.monotonic() + 30
    for bi, b in enumerate(m.buses):
        mine = set(nodes[bi * m.per_bus:(bi + 1) * m.per_bus])

        def boot(msg):
            n = msg.arbitration_id - 0x700
            if n in mine and len(msg.data) == 1 and msg.data[0] == 0:
                booted.add(n)
            return mine <= booted

        if m.recv_until(b, boot, deadline) is None:
            sys.exit(f"ext_master: FAIL: no boot-up from nodes {sorted(mine - booted)}")
    log(f"nine boot-ups after NMT reset ({time.monotonic() - t0:.2f} s)")
    for n in nodes:
        vendor = m.sdo_upload(n, 0x1018, 1)
        if vendor != 0x539:
            sys.exit(f"ext_master: FAIL: node {n} vendor 0x{vendor:X}")
        m.sdo_download(n, 0x1017, 0, 0, 2)          # heartbeat producer off
        m.sdo_download(n, 0x6060, 0, 10, 1)         # CST
        mon = a.period_us if a.sync_monitor_us is None else a.sync_monitor_us
        m.sdo_download(n, 0x1006, 0, mon, 4)        # SYNC monitoring
    log("SDO configuration done (vendor 0x539, CST, 0x1006, 0x1017)")
    m.nmt(0x01)

    cmds = {n: (0x0006, 0) for n in nodes}
    rows = []
    cycle = 0
    fb = None
    for _ in range(2000):  # the 402 walk, torque 0
        fb = m.cycle(nodes, cmds)
        cycle += 1
        if all(fb[n][0] & 0x6F == 0x27 for n in nodes):
            break
        cmds = {n: (walk(fb[n][0]), 0) for n in nodes}
    else:
        sys.exit(f"ext_master: FAIL: not all in Operation enabled: {fb}")
    log(f"all nine drives in Operation enabled after {cycle} SYNC cycles")

    hold_cycles = int(round(a.hold_s * 1e6 / a.period_us))
    start_pos = {n: fb[n][1] for n in nodes}
    worst = 0
    cmds = {n: (0x000F, torques[n - 1]) for n in nodes}
    for i in range(hold_cycles):
        fb = m.cycle(nodes, cmds)
        rows.append([cycle] + [torques[n - 1] for n in nodes])
        cycle += 1
        for n in nodes:
            if fb[n][0] & 0x6F != 0x27:
                sys.exit(f"ext_master: FAIL: node {n} left Operation enabled "
                         f"(statusword 0x{fb[n][0]:04X}) at hold cycle {i}; EMCY {m.emcy}")
            worst = max(worst, abs(fb[n][1] - start_pos[n]))
    log(f"held {hold_cycles} cycles ({a.hold_s} s of SYNC time) with torques {torques} per mille: "
        f"largest encoder change {worst} counts (tolerance {a.hold_tol_counts})")

    cmds = {n: (0x0002, 0) for n in nodes}
    qs = {}
    for i in range(a.quick_stop_cycles):
        fb = m.cycle(nodes, cmds)
        cycle += 1
        for n in nodes:
            sw = fb[n][0]
            if sw & 0x6F == 0x07 or sw & 0x4F == 0x40:  # quick stop active / switch on disabled
                qs.setdefault(n, i)
    m.nmt(0x02)  # stop every node: the run is over
    wall = time.monotonic() - t0
    log(f"quick stop: {len(qs)} of 9 drives left Operation enabled by the quick stop "
        f"(cycles {sorted(qs.values())}); final statuswords "
        + " ".join(f"{n}:0x{fb[n][0]:04X}" for n in nodes))
    log(f"{cycle} SYNC cycles in {wall:.1f} s wall ({cycle / wall:.0f} cycles/s); "
        f"EMCY received: {m.emcy if m.emcy else 'none'}")
    if a.commands_out:
        with open(a.commands_out, "w") as f:
            f.write("cycle," + ",".join(f"torque_permille_{n}" for n in nodes) + "\n")
            for r in rows:
                f.write(",".join(str(x) for x in r) + "\n")
    bad_emcy = [e for e in m.emcy if e[1] != 0]
    ok = worst <= a.hold_tol_counts and len(qs) == 9 and not bad_emcy
    log("PASS" if ok else f"FAIL: hold {worst} counts, quick stop {len(qs)}/9, EMCY {bad_emcy}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
