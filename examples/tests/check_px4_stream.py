#!/usr/bin/env python3
"""Checks the px4_offboard example's MAVLink stream with an independent
implementation: pymavlink (PyPI) decodes every datagram the example sends
over UDP, and the decoded setpoints must equal what the example logged.

Run from the repository root (`.ci/run` does, after installing pymavlink):

    python3 examples/tests/check_px4_stream.py
"""

import csv
import os
import socket
import struct
import subprocess
import sys
import threading

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

MAVLINK2_MAGIC = 0xFD
ATTITUDE_IGNORE = 128
SENDER = (1, 191)  # system 1, MAV_COMP_ID_ONBOARD_COMPUTER
TARGET = (1, 1)
LOG = "out/px4_offboard/setpoints.csv"


def f32(x):
    """x rounded to IEEE single precision, as MAVLink carries it."""
    return struct.unpack("<f", struct.pack("<f", float(x)))[0]


def fail(why):
    print(f"FAIL: {why}")
    sys.exit(1)


def main():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    # Unpaced, the example sends faster than a receiver may drain: a large
    # buffer keeps loopback from dropping anything.
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 16 << 20)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.2)
    port = sock.getsockname()[1]

    # Built first, so that the receiver does not wait through a compile.
    build = ["--release", "--example", "px4_offboard"]
    subprocess.run(["cargo", "build", "--quiet"] + build, check=True)
    cargo = ["cargo", "run", "--quiet"] + build + ["--"]
    datagrams = []
    done = threading.Event()

    def receive():
        while not done.is_set():
            try:
                datagrams.append(sock.recv(65536))
            except socket.timeout:
                pass

    receiver = threading.Thread(target=receive)
    receiver.start()
    run = subprocess.run(cargo + ["--target", f"127.0.0.1:{port}", "--fast"])
    # Let the last datagrams arrive.
    done.set()
    receiver.join()
    if run.returncode != 0:
        fail(f"the example exited with {run.returncode}")

    parser = mavlink.MAVLink(None)
    parser.robust_parsing = False  # a bad CRC or frame raises
    setpoints, heartbeats, sequences = [], [], []
    for d in datagrams:
        if d[0] != MAVLINK2_MAGIC:
            fail(f"not a MAVLink 2 frame (magic {d[0]:#x})")
        msgs = parser.parse_buffer(d) or []
        if len(msgs) != 1:
            fail(f"expected one message per datagram, got {len(msgs)}")
        m = msgs[0]
        if (m.get_srcSystem(), m.get_srcComponent()) != SENDER:
            fail(f"sender {m.get_srcSystem()}/{m.get_srcComponent()}")
        sequences.append(m.get_seq())
        if m.get_type() == "SET_ATTITUDE_TARGET":
            setpoints.append((m, m.get_seq()))
        elif m.get_type() == "HEARTBEAT":
            heartbeats.append(m)
        else:
            fail(f"unexpected message {m.get_type()}")

    # Nothing lost or reordered: sequence numbers step by one (mod 256).
    for a, b in zip(sequences, sequences[1:]):
        if (a + 1) % 256 != b:
            fail(f"sequence jumps from {a} to {b}")

    with open(LOG) as f:
        logged = list(csv.DictReader(f))
    if len(logged) != len(setpoints):
        fail(f"{len(setpoints)} setpoints decoded, {len(logged)} logged")
    for (m, seq), row in zip(setpoints, logged):
        if (m.target_system, m.target_component) != TARGET:
            fail(f"target {m.target_system}/{m.target_component}")
        if m.type_mask != ATTITUDE_IGNORE:
            fail(f"type mask {m.type_mask}, want {ATTITUDE_IGNORE} (rates + thrust)")
        if m.time_boot_ms != int(row["time_boot_ms"]) or seq != int(row["sequence"]):
            fail(f"tick {row['time_boot_ms']} ms / seq {row['sequence']} decoded as "
                 f"{m.time_boot_ms} ms / seq {seq}")
        decoded = (m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate, m.thrust)
        want = tuple(f32(row[k]) for k in ("roll_rate", "pitch_rate", "yaw_rate", "thrust"))
        if decoded != want:
            fail(f"at {m.time_boot_ms} ms decoded {decoded}, commanded {want}")
        if not 0.0 <= m.thrust <= 1.0:
            fail(f"thrust {m.thrust} outside [0, 1]")
        if abs(sum(q * q for q in m.q) - 1.0) > 1e-5:
            fail(f"attitude {m.q} is not a unit quaternion")

    flight_s = setpoints[-1][0].time_boot_ms / 1e3 if setpoints else 0.0
    if len(heartbeats) < int(flight_s):
        fail(f"{len(heartbeats)} heartbeats over {flight_s:.1f} s")
    for h in heartbeats:
        if (h.type, h.autopilot) != (mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                                     mavlink.MAV_AUTOPILOT_INVALID):
            fail(f"heartbeat type {h.type} autopilot {h.autopilot}")
    rates = [abs(m.body_roll_rate) + abs(m.body_pitch_rate) for m, _ in setpoints]
    if max(rates) == 0.0:
        fail("every setpoint has zero roll and pitch rate: nothing was flown")
    print(f"OK: {len(setpoints)} SET_ATTITUDE_TARGET and {len(heartbeats)} HEARTBEAT "
          f"frames over {flight_s:.2f} s decoded by pymavlink equal the commands "
          "(rates FRD and thrust bit-exact in float32, type mask ATTITUDE_IGNORE, "
          "no sequence gap)")


if __name__ == "__main__":
    main()
