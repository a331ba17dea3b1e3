#!/usr/bin/env python3
"""Run a URScript program on the UR5 (simulator) and record its real-time stream, without DDS.

Connects to the real-time port (30003 layout, components/ur5_adapter/include/lamina/ur5/rt/
rt_packet.hpp: big-endian int32 size, then doubles; time at byte 4, TCP force at 540, program
state at 1052 with 1 stopped / 2 playing), sends the program over the secondary (script) port,
and writes one JSON line per packet with the fields the UR5 adapter puts in RobotState and
`lamina report --states` reads (controller_time_s, tcp_force_n, program_running). Returns when
the program has played and stopped again, or after --timeout-s (exit 3); exit 4 after a protective stop
(safety mode 3 at byte 812).
"""
import argparse
import json
import socket
import struct
import sys
import time


def recv_exact(s, n):
    b = bytearray()
    while len(b) < n:
        chunk = s.recv(n - len(b))
        if not chunk:
            raise ConnectionError("real-time stream closed")
        b += chunk
    return bytes(b)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rt-port", type=int, required=True)
    ap.add_argument("--secondary-port", type=int, required=True)
    ap.add_argument("--script", required=True)
    ap.add_argument("--states-out", required=True)
    ap.add_argument("--timeout-s", type=float, default=300)
    a = ap.parse_args()
    rt = socket.create_connection(("127.0.0.1", a.rt_port), timeout=5)
    program = open(a.script, "rb").read()
    sent = played = pstop = False
    t_start = time.time()
    last_report = t_start
    n = 0
    with open(a.states_out, "w") as out:
        while True:
            size = struct.unpack(">i", recv_exact(rt, 4))[0]
            body = recv_exact(rt, size - 4)
            pkt = struct.pack(">i", size) + body
            t = struct.unpack_from(">d", pkt, 4)[0]
            force = list(struct.unpack_from(">6d", pkt, 540))
            state = int(struct.unpack_from(">d", pkt, 1052)[0]) if size >= 1060 else 0
            running = state == 2
            robot_mode = int(struct.unpack_from(">d", pkt, 756)[0])
            safety_mode = int(struct.unpack_from(">d", pkt, 812)[0])
            if safety_mode == 3 and not pstop:
                pstop = True
                print("      PROTECTIVE STOP at t = %.1f s (|F| %.1f N)" % (time.time() - t_start, sum(x * x for x in force[:3]) ** 0.5), flush=True)
            out.write(json.dumps({"controller_time_s": t, "tcp_force_n": force[:3], "tcp_torque_nm": force[3:],
                                  "program_running": running,
                                  "robot_mode": robot_mode, "safety_mode": safety_mode}) + "\n")
            n += 1
            if not sent:
                with socket.create_connection(("127.0.0.1", a.secondary_port), timeout=5) as sec:
                    sec.sendall(program if program.endswith(b"\n") else program + b"\n")
                sent = True
            played = played or running
            now = time.time()
            if now - last_report >= 5:
                f = sum(x * x for x in force[:3]) ** 0.5
                print("      t = %5.1f s, %s, |F| %.1f N" % (now - t_start, "running" if running else "waiting", f), flush=True)
                last_report = now
            if played and not running:
                print("      program %s after %.1f s (%d packets recorded)" % ("stopped by the protective stop" if pstop else "finished", now - t_start, n), flush=True)
                return 4 if pstop else 0
            if now - t_start > a.timeout_s:
                print("error: the program did not finish within %.0f s" % a.timeout_s, file=sys.stderr)
                return 3


if __name__ == "__main__":
    sys.exit(main())
