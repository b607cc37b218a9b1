#!/usr/bin/python3
"""Reads a candump log of the project with python-can's can.LogReader; prints the frame count
and how many are CAN FD with a 29-bit identifier."""
import sys

import can

frames = fd_ext = 0
for msg in can.LogReader(sys.argv[1]):
    frames += 1
    fd_ext += bool(msg.is_fd and msg.is_extended_id)
print("FRAMES", frames, fd_ext, flush=True)
