#!/usr/bin/env python3
"""The speed table of docs/camera.md: runs bench_render once and prints, per view, the frames
per second (CPU time) of the slowest and the fastest of the eight conditions.

Usage: python3 tools/bench/camera_table.py build/host
"""
import argparse
import csv
import io
import os
import subprocess
import sys

CONDITIONS = ["grass", "grass-hd", "mud", "snow", "fog", "rain", "sunrise", "night"]

# benchmark family (and supersample argument) -> the table's first three columns
VIEWS = [
    (("BM_Gray64x48", "0"), "gray 64 × 48", "demo (5 gates, 32 markers)", "3 (default)"),
    (("BM_Gray64x48_RaceCourse", None), "gray 64 × 48", "race course (20 gates, 110 markers)", "3 (default)"),
    (("BM_Gray64x48_RaceCourseNoAvx2", None), "gray 64 × 48, without AVX2 (scalar background, cv::warpPerspective)",
     "race course", "3 (default)"),
    (("BM_Gray64x48", "2"), "gray 64 × 48", "demo", "2"),
    (("BM_Gray64x48", "4"), "gray 64 × 48", "demo", "4"),
    (("BM_Color320x240", None), "colour 320 × 240", "demo", "2"),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build", help="the build folder (build/host)")
    a = ap.parse_args()
    binary = os.path.join(a.build, "tests/host_sim/render/bench_render")
    if not os.access(binary, os.X_OK):
        sys.exit(f"camera_table: {binary} is missing (make build first)")
    if sys.stderr.isatty():
        print("camera_table: running bench_render (about a minute) ...", file=sys.stderr)
    out = subprocess.run([binary, "--benchmark_format=csv"], check=True, capture_output=True, text=True).stdout
    fps = {}  # (family, supersample) -> [(fps, condition)]
    for row in csv.DictReader(io.StringIO(out)):
        name = row["name"].split("/")
        family, condition = name[0], int(name[1])
        key = (family, name[2] if len(name) > 2 else None)
        if row["time_unit"] != "us":
            sys.exit(f"camera_table: expected microseconds, got {row['time_unit']} for {row['name']}")
        fps.setdefault(key, []).append((1e6 / float(row["cpu_time"]), CONDITIONS[condition]))
    print("| view | scene | supersample | frames / s (CPU time), over the eight conditions |")
    print("|---|---|---|---|")
    for key, view, scene, ss in VIEWS:
        if key not in fps:
            sys.exit(f"camera_table: bench_render gave no {key[0]} rows")
        lo, hi = min(fps[key]), max(fps[key])
        print(f"| {view} | {scene} | {ss} | {lo[0]:.0f} ({lo[1]}) to {hi[0]:.0f} ({hi[1]}) |")


if __name__ == "__main__":
    main()
