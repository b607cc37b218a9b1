#!/usr/bin/python3
"""Records the SIL udp bus with python-can (interop test; run only inside netns_run.sh).

usage: python_can_record.py GROUP PORT OUT.log IDLE_S
Opens can.Bus(interface='udp_multicast'), prints READY, and records every frame with
python-can's own can.Logger (a .log file: python-can's canutils writer, which appends the
direction " R" to each candump line) until no frame arrived for IDLE_S seconds after the first
one, then prints the frame count.
"""
import sys
import time

import can


def main():
    group, port, out, idle_s = sys.argv[1], int(sys.argv[2]), sys.argv[3], float(sys.argv[4])
    bus = can.Bus(interface="udp_multicast", channel=group, port=port, fd=True)
    writer = can.Logger(out)
    print("READY", flush=True)
    frames = 0
    deadline = time.monotonic() + 30.0  # nothing at all within 30 s: give up
    while True:
        msg = bus.recv(timeout=0.1)
        now = time.monotonic()
        if msg is None:
            if now > deadline:
                break
            continue
        writer.on_message_received(msg)
        frames += 1
        deadline = now + idle_s
    writer.stop()
    bus.shutdown()
    print("FRAMES", frames, flush=True)
    return 0 if frames else 1


if __name__ == "__main__":
    sys.exit(main())
