#!/usr/bin/env python3
"""The speed table of docs/performance.md: every figure of issue 11, now against its goal.

Runs the project's benchmarks once (Google Benchmark binaries with JSON output,
and bench_sil over the udp bus in a private network namespace), then prints one Markdown
table. Where the goal is a ratio, both sides of the ratio come from this one run, so a busy
machine moves the absolute figures but much less the ratios.

Usage: tools/bench/bench_table.py BUILD_DIR [--repetitions N]
  (make bench runs it on build/host.)
"""
import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time


class BenchError(RuntimeError):
    pass


def progress(text):
    if sys.stderr.isatty():
        sys.stderr.write("\r\033[K" + text)
        sys.stderr.flush()


def run(cmd, what):
    start = time.monotonic()
    progress(f"{what} ...")
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise BenchError(f"{what} failed (exit {done.returncode}): {' '.join(cmd)}\n{done.stderr.strip()}")
    progress(f"{what} done in {time.monotonic() - start:.0f} s")
    return done.stdout


def google_benchmark(binary, bench_filter, repetitions, what):
    if not os.access(binary, os.X_OK):
        raise BenchError(f"{binary} is missing: build it first (make build)")
    # The JSON goes to a file: some benchmarks print their own summary lines on stdout.
    with tempfile.TemporaryDirectory() as tmp:
        json_path = os.path.join(tmp, "bench.json")
        cmd = [binary, f"--benchmark_filter={bench_filter}", f"--benchmark_out={json_path}",
               "--benchmark_out_format=json"]
        if repetitions > 1:
            cmd += [f"--benchmark_repetitions={repetitions}", "--benchmark_report_aggregates_only=true"]
        run(cmd, what)
        with open(json_path) as f:
            out = json.load(f)
    rows = {}
    for b in out["benchmarks"]:
        # With repetitions only the aggregates are reported; the median is the figure.
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        rows[name.removesuffix("/real_time")] = b
    if not rows:
        raise BenchError(f"{what}: no benchmark matched {bench_filter}")
    return rows


def need(rows, name):
    if name not in rows:
        raise BenchError(f"benchmark {name} is missing from the run (have: {', '.join(sorted(rows))})")
    return rows[name]


def per_second(row, counter):
    if counter not in row:
        raise BenchError(f"benchmark {row['name']} has no counter {counter}")
    return float(row[counter])


def seconds(row, key):
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[row["time_unit"]]
    return float(row[key]) * scale


CANNELLONI_SPEC = "udp://239.74.163.2:43113?format=cannelloni"


def bench_sil(build, netns_run, spec):
    """One bench_sil run on the bus `spec`: (in-process x, udp x, udp share of in-process)."""
    binary = os.path.join(build, "tools", "bench_sil")
    if not os.access(binary, os.X_OK):
        raise BenchError(f"{binary} is missing: build it first (make build)")
    out = run([netns_run, binary, "--pilot", "cfn", "--perception", "--time-limit", "20", "--no-faults",
               "--can", spec, "--out", "out/bench-sil"], f"bench_sil (the paper's system over {spec})")
    m_in = re.search(r"^in-process\s+([\d.]+) s wall\s+([\d.]+)x real time", out, re.M)
    m_udp = re.search(r"^udp \+ fc_sil\s+([\d.]+) s wall\s+([\d.]+)x real time\s+\(([\d.]+) of in-process\)", out, re.M)
    if not m_in or not m_udp:
        raise BenchError("bench_sil printed no in-process / udp lines:\n" + out)
    return float(m_in.group(2)), float(m_udp.group(2)), float(m_udp.group(3))


def bench_sil_formats(build, netns_run, reps):
    """bench_sil in both wire formats, alternating, `reps` runs each: the median run by ratio."""
    runs = {"udp": [], CANNELLONI_SPEC: []}
    for _ in range(reps):
        for spec in runs:
            runs[spec].append(bench_sil(build, netns_run, spec))
    return {spec: sorted(r, key=lambda t: t[2])[len(r) // 2] for spec, r in runs.items()}


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build", help="the build folder (build/host)")
    ap.add_argument("--repetitions", type=int, default=3, help="repetitions of each benchmark (median kept)")
    ap.add_argument("--netns-run", default="tests/transport/netns_run.sh",
                    help="runs a command in a private network namespace (the udp bus stays on loopback)")
    a = ap.parse_args()
    b = a.build
    reps = a.repetitions

    race = google_benchmark(os.path.join(b, "host_sim/eval/bench_race"), ".", reps,
                            "bench_race (physics, races, plot)")
    render = google_benchmark(os.path.join(b, "tests/host_sim/render/bench_render"),
                              "BM_Gray64x48_RaceCourse(NoAvx2|Supersample2)?/", reps,
                              "bench_render (64x48 frames, 8 conditions, with and without the AVX2 builds, "
                              "and at 2x supersampling)")
    nn = google_benchmark(os.path.join(b, "tools/export/bench_nn"), "BM_Perception(Int8Firmware|Int8FirmwareAvx2|FloatEigen)$", reps,
                          "bench_nn (int8 and float perception)")
    sil = bench_sil_formats(b, a.netns_run, reps)
    progress("")

    def rt(name):
        return per_second(need(race, name), "sim_s")

    physics = rt("BM_PhysicsAlone")
    race_gt = rt("BM_RaceInProcess")
    race_cam = rt("BM_RaceInProcessWithCamera")
    paper = rt("BM_RacePaperSystemInProcess")
    # The plot's share of a race: both "real-time factors" are of the same 20 s, so the ratio of
    # wall times is the inverse ratio of the factors.
    plot_share = race_gt / rt("BM_TrajectoryPlot20s")
    frames = [seconds(r, "cpu_time") for name, r in render.items() if name.startswith("BM_Gray64x48_RaceCourse/")]
    frame_mean, frame_max = statistics.mean(frames), max(frames)
    # The builds a CPU without AVX2 takes (host_sim/render/background.hpp, ground_warp.hpp).
    scalar_frames = [seconds(r, "cpu_time") for name, r in render.items() if "NoAvx2/" in name]
    int8 = seconds(need(nn, "BM_PerceptionInt8Firmware"), "cpu_time")
    # The kernels capped at AVX2: what a CPU without AVX-512 VNNI takes (firmware/core/nn/kernels.hpp).
    int8_avx2 = seconds(need(nn, "BM_PerceptionInt8FirmwareAvx2"), "cpu_time")
    eigen = nn.get("BM_PerceptionFloatEigen")
    eigen_s = seconds(eigen, "cpu_time") if eigen else None

    rows = []

    def row(stage, now, goal, met):
        rows.append((stage, now, goal, "yes" if met else "**no**"))

    row("whole in-process race, ground-truth waypoints (`BM_RaceInProcess`)", f"{race_gt:.1f}× real time",
        "≥ 60×", race_gt >= 60)
    row("whole in-process race with the camera at 60 Hz (`BM_RaceInProcessWithCamera`)",
        f"{race_cam:.1f}×", "≥ 40×", race_cam >= 40)
    row("the paper's system: camera + int8 perception + CFN, in process (`BM_RacePaperSystemInProcess`)",
        f"{paper:.1f}×", "≥ 30×", paper >= 30)
    for spec, label in ((CANNELLONI_SPEC, "the same over the udp bus with `fc_sil`, several frames per datagram "
                         "(`bench_sil --pilot cfn --perception --can '…?format=cannelloni'`)"),
                        ("udp", "the same, one frame per datagram (python-can's format, the bus's default: "
                         "`--can udp`)")):
        sil_in, sil_udp, sil_ratio = sil[spec]
        # Three decimals, as bench_sil prints them: at two, 0.795 would read 0.80 beside a "no".
        row(label, f"{sil_ratio:.3f} of in-process ({sil_udp:.1f}× against {sil_in:.1f}×)", "≥ 0.8 of in-process",
            sil_ratio >= 0.8)
    row("physics alone (Simbody, one RungeKutta3 step per 2 ms, `BM_PhysicsAlone`)", f"{physics:.1f}×", "≥ 100×", physics >= 100)
    row("camera, 64×48 frame (`BM_Gray64x48_RaceCourse`, 8 conditions)",
        f"{frame_mean * 1e3:.3f} ms CPU mean, {frame_max * 1e3:.3f} ms slowest condition (without AVX2: "
        f"{statistics.mean(scalar_frames) * 1e3:.3f} and {max(scalar_frames) * 1e3:.3f} ms)", "≤ 0.1 ms",
        frame_max <= 1e-4)
    if eigen_s is not None:
        row("int8 perception on the host (`BM_PerceptionInt8Firmware`)",
            f"{int8 * 1e3:.3f} ms, {eigen_s / int8:.2f}× the speed of the Eigen float model ({eigen_s * 1e3:.3f} ms; "
            f"without AVX-512 VNNI: {int8_avx2 * 1e3:.3f} ms)",
            "≤ 0.25 ms, and faster than the Eigen float model", int8 <= 2.5e-4 and int8 < eigen_s)
    else:
        row("int8 perception on the host (`BM_PerceptionInt8Firmware`)", f"{int8 * 1e3:.3f} ms "
            f"(without AVX-512 VNNI: {int8_avx2 * 1e3:.3f} ms; no Eigen float model in this build)", "≤ 0.25 ms, and faster than the Eigen float model", False)
    row("trajectory PNG of a race (`BM_TrajectoryPlot20s` over `BM_RaceInProcess`)",
        f"{100 * plot_share:.1f} % of the race", "≤ 5 % of the race", plot_share <= 0.05)

    print(f"Machine: {os.cpu_count()} CPUs, {cpu_model()}; median of {reps} repetitions.")
    print()
    print("| stage | now | goal | met |")
    print("|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    # The physics step before 2026-12-25 (RungeKutta2 every 1 ms, docs/physics.md), measured in
    # the same run: not what races fly, so it answers no goal above.
    print()
    print("With `--physics rk2-1ms` (two RungeKutta2 steps per 2 ms firmware step, the races' step until "
          "2026-12-25; docs/physics.md), same run:")
    print()
    print("| stage | with rk2-1ms | default (above) |")
    print("|---|---|---|")
    for stage, name, default in (("physics alone (`BM_PhysicsAloneRk2Every1ms`)", "BM_PhysicsAloneRk2Every1ms", physics),
                                 ("whole in-process race, ground-truth waypoints (`BM_RaceInProcessRk2Every1ms`)",
                                  "BM_RaceInProcessRk2Every1ms", race_gt),
                                 ("the paper's system, in process (`BM_RacePaperSystemInProcessRk2Every1ms`)",
                                  "BM_RacePaperSystemInProcessRk2Every1ms", paper)):
        print(f"| {stage} | {rt(name):.1f}× | {default:.1f}× |")
    # Fewer pixels, measured in the same run: not the shipped network's camera (its frames were
    # drawn at 3x), so it answers no goal above either (docs/performance.md).
    ss2_frames = [seconds(r, "cpu_time") for name, r in render.items() if "Supersample2/" in name]
    print()
    print("With `--camera-supersample 2` (the camera drawn at 2× the output resolution instead of 3×; not the "
          "shipped network's camera, docs/performance.md), same run:")
    print()
    print("| stage | with --camera-supersample 2 | default (above) |")
    print("|---|---|---|")
    for stage, name, default in (("whole in-process race with the camera at 60 Hz (`BM_RaceInProcessWithCameraSupersample2`)",
                                  "BM_RaceInProcessWithCameraSupersample2", race_cam),
                                 ("the paper's system, in process (`BM_RacePaperSystemInProcessSupersample2`)",
                                  "BM_RacePaperSystemInProcessSupersample2", paper)):
        print(f"| {stage} | {rt(name):.1f}× | {default:.1f}× |")
    print(f"| camera, 64×48 frame (`BM_Gray64x48_RaceCourseSupersample2`), mean / slowest condition | "
          f"{1e3 * statistics.mean(ss2_frames):.3f} / {1e3 * max(ss2_frames):.3f} ms | "
          f"{1e3 * statistics.mean(frames):.3f} / {1e3 * max(frames):.3f} ms |")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BenchError as e:
        progress("")
        print(f"bench_table: {e}", file=sys.stderr)
        sys.exit(1)
