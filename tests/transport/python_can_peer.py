#!/usr/bin/python3
"""python-can side of the udp_multicast interop test (run only inside netns_run.sh).

1. Opens python-can's own UdpMulticastBus on GROUP:PORT and, beside it, a raw socket on the
   same group to see the datagrams themselves.
2. Announces itself with READY frames until the C++ side's first frame arrives.
3. Checks the C++ frames against the shared pattern, and that every raw datagram from the
   C++ side has exactly python-can's keys and passes python-can's own unpack_message(check=True).
4. Sends its own pattern back, then DONE. Exit status 0 means every check passed.
"""
import socket
import sys
import time

import can
import msgpack
from can.interfaces.udp_multicast.utils import unpack_message

READY_ID = 0x1FFFFF00
DONE_ID = 0x1FFFFF01
CPP_BASE = 0x10600000
PY_BASE = 0x10700000
# As the C++ side's kLengths: the last five are one segmented send there.
LENGTHS = [0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64, 64, 64, 64, 12]
KEYS = {"timestamp", "arbitration_id", "is_extended_id", "is_remote_frame", "is_error_frame",
        "channel", "dlc", "data", "is_fd", "bitrate_switch", "error_state_indicator"}


def pattern(base, i):
    length = LENGTHS[i]
    return base + i, bytes((i * 31 + j) & 0xFF for j in range(length))


def fail(reason):
    print("PY FAIL:", reason, flush=True)
    sys.exit(1)


def main():
    group, port = sys.argv[1], int(sys.argv[2])
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    raw.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    raw.bind(("", port))
    raw.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                   socket.inet_aton(group) + socket.inet_aton("127.0.0.1"))
    raw.settimeout(0.0)
    bus = can.Bus(interface="udp_multicast", channel=group, port=port)

    received = {}
    classic_seen = False
    deadline = time.monotonic() + 20.0
    next_ready = 0.0
    while len(received) < len(LENGTHS) or not classic_seen:
        now = time.monotonic()
        if now > deadline:
            fail("timed out waiting for C++ frames; got %d" % len(received))
        if not received and now >= next_ready:
            bus.send(can.Message(arbitration_id=READY_ID, is_extended_id=True, is_fd=True,
                                 bitrate_switch=True, data=b""))
            next_ready = now + 0.05
        msg = bus.recv(0.02)
        if msg is None or msg.arbitration_id in (READY_ID, DONE_ID):
            continue
        if msg.arbitration_id == 0x123 and not msg.is_extended_id:
            if msg.is_fd or bytes(msg.data) != b"\x11\x22\x33":
                fail("classic frame wrong: %r" % msg)
            classic_seen = True
            continue
        i = msg.arbitration_id - CPP_BASE
        if not 0 <= i < len(LENGTHS):
            fail("unexpected id %X" % msg.arbitration_id)
        want_id, want_data = pattern(CPP_BASE, i)
        if bytes(msg.data) != want_data or not msg.is_fd or not msg.is_extended_id or not msg.bitrate_switch:
            fail("frame %d differs: %r" % (i, msg))
        received[i] = True
    print("PY: received %d FD frames and the classic frame from C++" % len(received), flush=True)

    raw_checked = 0
    while True:
        try:
            datagram, sender = raw.recvfrom(4096)
        except BlockingIOError:
            break
        as_dict = msgpack.unpackb(datagram, raw=False)
        if as_dict["arbitration_id"] in (READY_ID, DONE_ID):
            continue
        if set(as_dict) != KEYS:
            fail("datagram keys %s != %s" % (sorted(as_dict), sorted(KEYS)))
        if not sender[0].startswith("127."):
            fail("datagram from %s" % sender[0])
        unpack_message(datagram, check=True)
        raw_checked += 1
    if raw_checked < len(LENGTHS) + 1:
        fail("raw socket saw only %d C++ datagrams" % raw_checked)
    print("PY: %d raw datagrams have exactly python-can's keys and pass unpack_message(check=True)"
          % raw_checked, flush=True)

    for i in range(len(LENGTHS)):
        arbitration_id, data = pattern(PY_BASE, i)
        bus.send(can.Message(arbitration_id=arbitration_id, is_extended_id=True, is_fd=True,
                             bitrate_switch=True, data=data))
    bus.send(can.Message(arbitration_id=DONE_ID, is_extended_id=True, is_fd=True, data=b""))
    print("PY: sent %d frames and DONE" % len(LENGTHS), flush=True)
    bus.shutdown()


if __name__ == "__main__":
    main()
