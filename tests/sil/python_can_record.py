#!/usr/bin/python3
"""Records the SIL udp bus with python-can (interop test; run only inside netns_run.sh).

usage: python_can_record.py GROUP PORT OUT.log IDLE_S
Opens can.Bus(interface='udp_multicast'), prints READY, writes every frame as a candump -l line
until no frame arrived for IDLE_S seconds after the first one, then prints the frame count.
(python-can 4.1's can.Logger appends a direction " R"/" T" to each line, which candump -l does
not write and the project's reader rejects, so the lines are formatted here.)
"""
import sys
import time

import can


def main():
    group, port, out, idle_s = sys.argv[1], int(sys.argv[2]), sys.argv[3], float(sys.argv[4])
    bus = can.Bus(interface="udp_multicast", channel=group, port=port, fd=True)
    writer = open(out, "w")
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
        ident = ("%08X" if msg.is_extended_id else "%03X") % msg.arbitration_id
        if msg.is_fd:
            flags = (1 if msg.bitrate_switch else 0) | (2 if msg.error_state_indicator else 0)
            body = "%s##%X%s" % (ident, flags, msg.data.hex().upper())
        else:
            body = "%s#%s" % (ident, msg.data.hex().upper())
        writer.write("(%017.6f) can0 %s\n" % (msg.timestamp, body))
        frames += 1
        deadline = now + idle_s
    writer.close()
    bus.shutdown()
    print("FRAMES", frames, flush=True)
    return 0 if frames else 1


if __name__ == "__main__":
    sys.exit(main())
