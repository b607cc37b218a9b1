#!/usr/bin/env python3
"""Writes the 14 designed cfn-track-1 files in train/ and test/, and the seeded random ones in
gen-train/ and gen-val/ (the JSON files are the product; this script only records how they
were made). Deterministic: the random tracks come from fixed seeds.

Each track is a closed curve (turtle lines and arcs, or a parametric curve), sampled densely,
then resampled with point spacing that shrinks in tight turns (so the Catmull-Rom spline keeps
the designed radius), then given a height profile and gates spread evenly in arc length.

Run: python3 host_sim/tracks/generate_tracks.py   (from the repository root)
"""
import json
import math
import os
import random

FIELD_X, FIELD_Y = 55.0, 35.0  # football-stadium-sized field, metres, centred on the origin
DENSE_STEP = 0.2
SPACING_MAX = 6.0
SPACING_PER_RADIUS = 0.4


RAMP = 0.35  # fraction of a turn at each end over which its curvature eases in (sin^2)


def eased_heading(u):
    """Heading fraction (0..1) at turn fraction u: curvature ramps in and out smoothly, because a
    Catmull-Rom spline through a line-to-arc step overshoots the arc's curvature by ~1.6x."""
    def cum(v):
        if v < RAMP:
            return v / 2 - RAMP / (2 * math.pi) * math.sin(math.pi * v / RAMP)
        return RAMP / 2 + (v - RAMP)
    total = 1 - RAMP
    return (cum(u) if u <= 0.5 else total - cum(1 - u)) / total


def turtle(commands):
    """commands: ("line", length) | ("arc", r, degrees; + left, - right), where r is the
    tightest radius of the eased turn. Start at (0, 0) heading east."""
    x, y, h = 0.0, 0.0, 0.0
    pts = [(x, y)]
    for c in commands:
        if c[0] == "line":
            n = max(1, int(round(c[1] / DENSE_STEP)))
            for _ in range(n):
                x += math.cos(h) * c[1] / n
                y += math.sin(h) * c[1] / n
                pts.append((x, y))
        else:
            r, turn = c[1], math.radians(c[2])
            length = abs(turn) * r / (1 - RAMP)  # peak curvature 1/r
            n = max(1, int(round(length / DENSE_STEP)))
            sub = 20  # midpoint-rule substeps per output point
            for k in range(n):
                for q in range(sub):
                    u = (k * sub + q + 0.5) / (n * sub)
                    hk = h + turn * eased_heading(u)
                    x += math.cos(hk) * length / (n * sub)
                    y += math.sin(hk) * length / (n * sub)
                pts.append((x, y))
            h += turn
    err = math.hypot(pts[-1][0] - pts[0][0], pts[-1][1] - pts[0][1])
    assert err < 1e-3, f"turtle path does not close: {err:.3f} m"
    return pts[:-1]


def turn_offset(r, deg):
    """(forward, left) displacement of one eased turn, for designs that close by arithmetic."""
    return turtle_open([("arc", r, deg)])[-1]


def turtle_open(commands):
    x, y, h = 0.0, 0.0, 0.0
    for c in commands:
        if c[0] == "line":
            x += math.cos(h) * c[1]
            y += math.sin(h) * c[1]
        else:
            r, turn = c[1], math.radians(c[2])
            length = abs(turn) * r / (1 - RAMP)
            n = 20000
            for q in range(n):
                hk = h + turn * eased_heading((q + 0.5) / n)
                x += math.cos(hk) * length / n
                y += math.sin(hk) * length / n
            h += turn
    return [(x, y)]


def parametric(fx, fy, n=6000):
    return [(fx(2 * math.pi * k / n), fy(2 * math.pi * k / n)) for k in range(n)]


def local_radius(pts, i, k=5):
    n = len(pts)
    a, b, c = pts[(i - k) % n], pts[i], pts[(i + k) % n]
    ab = math.dist(a, b)
    bc = math.dist(b, c)
    ca = math.dist(c, a)
    cross = abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
    return float("inf") if cross < 1e-12 else ab * bc * ca / (2 * cross)


def resample(pts, start_fraction=0.0):
    n = len(pts)
    cum = [0.0]
    for i in range(1, n + 1):
        cum.append(cum[-1] + math.dist(pts[i - 1], pts[i % n]))
    length = cum[-1]
    # Uniform spacing, a fraction of the tightest designed radius: Catmull-Rom curvature jumps
    # at the points, and jumps most where the spacing changes, so keep it even and dense.
    r_min = min(local_radius(pts, i) for i in range(n))
    count = max(8, int(math.ceil(length / min(SPACING_MAX, SPACING_PER_RADIUS * r_min))))
    spacing = length / count
    # Points at exact arc positions (interpolated along the dense polyline), so that the
    # spacing does not jitter by the dense step.
    out = []
    s0 = start_fraction * length
    j = 0
    for k in range(count):
        s = (s0 + k * spacing) % length
        while not (cum[j] <= s < cum[j + 1]):
            j = (j + 1) % n
        f = (s - cum[j]) / (cum[j + 1] - cum[j])
        p, q = pts[j], pts[(j + 1) % n]
        out.append((p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])))
    return out, length


def build(name, pts2d, z_of_f, gates, laps=2, corridor=3.5, start_fraction=0.0,
          min_gate_radius=0.0):
    """min_gate_radius: no gate where the path turns tighter than this (radius over a 5 m
    chord); each goes to the nearest point that does not."""
    pts, _ = resample(pts2d, start_fraction)
    # Centre the bounding box on the field's origin.
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    ox, oy = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
    pts = [(p[0] - ox, p[1] - oy) for p in pts]
    print(f"{name}: x span {max(xs) - min(xs):.1f} m, y span {max(ys) - min(ys):.1f} m")
    n = len(pts)
    cum = [0.0]
    for i in range(1, n):
        cum.append(cum[-1] + math.dist(pts[i - 1], pts[i]))
    length = cum[-1] + math.dist(pts[-1], pts[0])
    gate_at = {}
    g = len(gates)
    chord = max(1, round(2.5 / (length / n)))
    straight_enough = [i for i in range(1, n) if local_radius(pts, i, chord) >= min_gate_radius]
    for k, (w, h) in enumerate(gates):
        target = (k + 0.5) / g * length
        best = min((i for i in straight_enough if i not in gate_at), key=lambda i: abs(cum[i] - target))
        gate_at[best] = (w, h)
    path = []
    for i, (x, y) in enumerate(pts):
        z = z_of_f(cum[i] / length)
        assert abs(x) <= FIELD_X - 2 and abs(y) <= FIELD_Y - 2, f"{name}: point {i} outside field"
        assert 1.5 <= z <= 8.0, f"{name}: point {i} height {z}"
        p = {"pos": [round(x, 3), round(y, 3), round(z, 3)]}
        if i in gate_at:
            w, h = gate_at[i]
            assert z - h / 2 >= 0.25, f"{name}: gate at point {i} touches the ground"
            p["gate"] = {"width_m": w, "height_m": h}
        path.append(p)
    return {"format": "cfn-track-1", "name": name, "laps": laps,
            "corridor_half_width_m": corridor, "path": path}


def const(z):
    return lambda f: z


def wave(z_mid, amp, periods=1, phase=0.0):
    return lambda f: z_mid - amp * math.cos(2 * math.pi * (periods * f + phase))


def sizes(pattern, count):
    return [pattern[k % len(pattern)] for k in range(count)]


def bump(r, deg=45):  # a chicane: left deg, right 2 deg, left deg -> back on the same line
    return [("arc", r, deg), ("arc", r, -2 * deg), ("arc", r, deg)]


def weave(r, deg, k):
    """A slalom: left deg, then k pairs (right 2 deg, left 2 deg), right 2 deg, left deg.
    Its heading is odd about the middle, so it ends on the line it started on."""
    return ([("arc", r, deg)] + [("arc", r, -2 * deg), ("arc", r, 2 * deg)] * k +
            [("arc", r, -2 * deg), ("arc", r, deg)])


def hull(points):
    pts = sorted(set(points))
    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1]) -
                                     (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out
    lower, upper = half(pts), half(reversed(pts))
    return lower[:-1] + upper[:-1]


def densify(poly):
    out = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        n = max(1, int(math.dist(a, b) / DENSE_STEP))
        out += [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n)]
    return out


def belt(c1, r1, c2, r2):
    """The closed curve around two circles (a teardrop when the radii differ), CCW."""
    circle = lambda c, r: [(c[0] + r * math.cos(2 * math.pi * k / 2000),
                            c[1] + r * math.sin(2 * math.pi * k / 2000)) for k in range(2000)]
    return densify(hull(circle(c1, r1) + circle(c2, r2)))


def fits_field(pts):
    """A random loop's drawing fits the field with 4 m to spare on each side."""
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return max(xs) - min(xs) <= 2 * (FIELD_X - 4) and max(ys) - min(ys) <= 2 * (FIELD_Y - 4)


def gates_for(pts):
    """About one gate per 22 m of a random loop, 6 to 15 of them."""
    length = sum(math.dist(pts[i - 1], pts[i]) for i in range(len(pts)))
    return sizes(W, min(15, max(6, int(round(length / 22)))))


def generated(split, count, seed):
    """Seeded random tracks for the perception network's data only (docs/training.md): more
    shapes than the 7 designed training tracks, so the network learns gates and turns rather
    than the views of 7 particular courses. A star-shaped loop r(t) = 1 + sum a_k cos(k t + p_k)
    (never self-crossing) or, every fourth from the second, a figure-eight crossing itself 5 m
    apart in height; drawn again until its tightest turn is at least 7 m, no two parts of a loop
    come within 8 m, and it fits the field."""
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        eight = len(out) % 4 == 1
        sx, sy = rng.uniform(36, 50), rng.uniform(18, 30)
        if eight:
            pts = parametric(lambda t: sx * math.sin(t), lambda t: sy * math.sin(2 * t))
            amp = rng.uniform(2.2, 2.5)
            z_of_f = (lambda a: lambda f: 4.5 + a * math.cos(2 * math.pi * f))(amp)
        else:
            harm = [(k, rng.uniform(0.0, 0.32 / k ** 0.5), rng.uniform(0, 2 * math.pi)) for k in (2, 3, 4, 5)]
            r = lambda t: 1 + sum(a * math.cos(k * t + p) for k, a, p in harm)
            pts = parametric(lambda t: sx * r(t) * math.cos(t), lambda t: sy * r(t) * math.sin(t))
            z_mid = rng.uniform(2.8, 4.5)
            amp = rng.uniform(0.0, min(2.5, z_mid - 2.0))
            z_of_f = wave(z_mid, amp, rng.choice([1, 2, 3]), rng.random())
        if not fits_field(pts):
            continue
        if min(local_radius(pts, i, 25) for i in range(0, len(pts), 5)) < 7.0:
            continue
        coarse = pts[::30]  # no two parts more than 20 m apart along the loop within 8 m
        arc = math.dist(coarse[0], coarse[1])
        gap = min((math.dist(a, b) for i, a in enumerate(coarse) for j, b in enumerate(coarse)
                   if min(j - i, len(coarse) - (j - i)) * arc > 20 and j > i), default=1e9)
        if not eight and gap < 8.0:
            continue
        gates = gates_for(pts)
        name = f"{split}-{len(out) + 1:02d}-{'eight' if eight else 'loop'}"
        start = 0.0 if eight else rng.random()  # an eight's crossing at its highest and lowest
        out.append(build(name, pts, z_of_f, gates, corridor=rng.choice([3.0, 3.5, 4.0]),
                         start_fraction=start))
    return out


def generated_tight(split, count, seed, first):
    """The harder family, numbered from `first`: tight turns (radius 6-11 m, the design limit
    is 6) and steep climbs (up to 3 m either side of the middle height, 2 or 3 waves a lap).
    Alternately a teardrop (the belt around two circles) and a stadium (two straights, two
    half turns)."""
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        k = first + len(out)
        if len(out) % 2 == 0:
            r1, r2 = rng.uniform(7, 11), rng.uniform(7, 18)  # no easing: the spline tightens it
            d = rng.uniform(45, 100 - r1 - r2)
            pts, kind = belt((-d / 2, 0), r1, (d / 2, 0), r2), "teardrop"
        else:
            r, length = rng.uniform(6, 11), rng.uniform(35, 80)
            pts, kind = turtle([("line", length), ("arc", r, 180), ("line", length), ("arc", r, 180)]), "stadium"
        z_mid = rng.uniform(3.5, 4.75)
        z_of_f = wave(z_mid, rng.uniform(1.5, z_mid - 1.75), rng.choice([2, 3]), rng.random())
        if not fits_field(pts):
            continue
        gates = gates_for(pts)
        out.append(build(f"{split}-{k:02d}-{kind}", pts, z_of_f, gates,
                         corridor=rng.choice([3.0, 3.5, 4.0]), start_fraction=rng.random()))
    return out


def notch(r, width, depth, inward):
    """Four 90-degree turns of radius r off a straight and back onto it: into the loop (inward,
    the path turns left first, the loop being counter-clockwise) or out of it. The two legs are
    `width` apart, the far side `depth` from the straight. Moves the turtle width + 2 a forward
    (a = the turn's offset), none sideways."""
    a = turn_offset(r, 90)[0]
    s = 1 if inward else -1
    return [("arc", r, 90 * s), ("line", depth - 2 * a), ("arc", r, -90 * s),
            ("line", width - 2 * a), ("arc", r, -90 * s), ("line", depth - 2 * a),
            ("arc", r, 90 * s)]


def far_apart(pts, min_gap=8.0, along=20.0):
    """No two parts of a loop more than `along` metres apart along it come within `min_gap`."""
    coarse = pts[::30]
    arc = math.dist(coarse[0], coarse[1])
    return all(math.dist(a, b) >= min_gap
               for i, a in enumerate(coarse) for j, b in enumerate(coarse)
               if j > i and min(j - i, len(coarse) - (j - i)) * arc > along)


def generated_courses(split, count, seed, first=1):
    """The third family, for the CFN's learning and its held-out checks (docs/training.md):
    race courses built from the elements a course designer uses. A rectangle with eased
    90-degree corners (radius 6.5-11 m), each side carrying up to two of: a notch into the
    loop or a tab out of it (four tight turns: a hairpin pair with an S between), a chicane
    (three arcs, 25-40 degrees), a slalom; the rest straight. Heights: 1-3 waves of up to
    2.5 m. Drawn again until it fits the field and no two parts of it come within 8 m. Its
    gates stand where the path turns no tighter than 15 m (a gate in the apex of a tight
    corner is hit by a pilot cutting it: with gates anywhere, PID1 on ground truth reset 20
    times on 7 of the 32 courses, each of the three looked at in a corner's gate; with the rule,
    it passes every gate)."""
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        r = rng.uniform(6.5, 11)
        a = turn_offset(r, 90)[0]
        sides = [rng.uniform(60, 100), rng.uniform(36, 60)]
        commands = []
        ok = True
        for k in range(4):
            length = sides[k % 2] - 2 * a  # forward room between this side's two corners
            feats = []
            for _ in range(2 if k % 2 == 0 else 1):
                kind = rng.choice(["none", "none", "notch", "tab", "chicane", "slalom"])
                if kind in ("notch", "tab"):
                    width = rng.uniform(2 * a + 2, 2 * a + 14)
                    depth = rng.uniform(2 * a + 2, 2 * a + (12 if kind == "tab" else 18))
                    feats.append(notch(r, width, depth, kind == "notch"))
                elif kind == "chicane":
                    feats.append(bump(rng.uniform(8, 12), rng.uniform(25, 40)))
                elif kind == "slalom":
                    feats.append(weave(rng.uniform(9, 12), 20, 1))
            free = length - sum(turtle_open(f)[-1][0] for f in feats)
            gap = free / (len(feats) + 1)
            if gap < 4.0:
                ok = False
                break
            side = [("line", gap)]
            for f in feats:
                side += f + [("line", gap)]
            commands += side + [("arc", r, 90)]
        if not ok:
            continue
        pts = turtle(commands)
        if not fits_field(pts) or not far_apart(pts):
            continue
        z_mid = rng.uniform(3.0, 4.5)
        z_of_f = wave(z_mid, rng.uniform(0.0, min(2.5, z_mid - 1.75)), rng.choice([1, 2, 3]),
                      rng.random())
        out.append(build(f"{split}-{first + len(out):02d}-course", pts, z_of_f, gates_for(pts),
                         corridor=rng.choice([3.0, 3.5, 4.0]), start_fraction=rng.random(),
                         min_gate_radius=15.0))
    return out


R90 = turn_offset(9, 90)[0]  # forward offset of an eased 90-degree turn of radius 9
W = [(2.5, 2.5), (2.0, 2.0), (3.0, 2.5), (2.5, 2.0), (2.0, 2.5), (3.0, 3.0)]

TRACKS = {
    "test": [
        build("test-01-oval",
              turtle([("line", 50), ("arc", 15, 180), ("line", 50), ("arc", 15, 180)]),
              const(2.5), sizes(W, 8), start_fraction=0.05),
        build("test-02-figure-eight",
              parametric(lambda t: 47 * math.sin(t), lambda t: 24 * math.sin(2 * t)),
              lambda f: 4.5 + 2.5 * math.cos(2 * math.pi * f), sizes(W, 10), corridor=3.0),
        build("test-03-hairpin", belt((-30, 0), 16, (38, 0), 7),
              wave(3.0, 1.0), sizes(W, 7), start_fraction=0.75),
        build("test-04-s-curve",
              turtle([("line", 5)] + bump(8, 35) + [("line", 4)] + bump(8, 35) + [("line", 5),
                     ("arc", 10, 90), ("line", 16), ("arc", 10, 90),
                     ("line", 5 + 4 + 5 + 2 * turtle_open(bump(8, 35))[-1][0]),
                     ("arc", 10, 90), ("line", 16), ("arc", 10, 90)]),
              wave(3.0, 0.8, 2), sizes(W, 9), corridor=3.0),
        build("test-05-climb-dive",
              turtle([("line", 45), ("arc", 14, 180), ("line", 45), ("arc", 14, 180)]),
              wave(4.75, 3.25, 2), sizes(W, 8), corridor=4.0, start_fraction=0.1),
        build("test-06-l-shape",
              # Closes when the long sides equal the short ones plus two turn offsets.
              turtle([("line", 50 + 2 * R90), ("arc", 9, 90), ("line", 10 + 2 * R90),
                      ("arc", 9, 90), ("line", 25), ("arc", 9, 90), ("line", 4), ("arc", 9, -90),
                      ("line", 25), ("arc", 9, 90), ("line", 6), ("arc", 9, 90)]),
              wave(3.5, 1.5, 1, 0.25), sizes(W, 12), start_fraction=0.02),
        build("test-07-serpentine",
              turtle([("line", 46), ("arc", 8, 180), ("line", 28), ("arc", 8, -180), ("line", 28),
                      ("arc", 8, 180), ("line", 46), ("arc", 24, 180)]),
              wave(3.0, 1.2, 3), sizes(W, 14), corridor=3.0, start_fraction=0.02),
    ],
    "train": [
        build("train-01-rounded-rectangle",
              turtle([("line", 60), ("arc", 10, 90), ("line", 25), ("arc", 10, 90),
                      ("line", 60), ("arc", 10, 90), ("line", 25), ("arc", 10, 90)]),
              const(3.0), sizes(W, 10), start_fraction=0.03),
        build("train-02-ellipse-climb",
              parametric(lambda t: 46 * math.cos(t), lambda t: 28 * math.sin(t)),
              wave(4.5, 3.0), sizes(W, 8), corridor=4.0),
        build("train-03-figure-eight",
              parametric(lambda t: 40 * math.sin(t), lambda t: 20 * math.sin(2 * t)),
              lambda f: 4.0 + 2.5 * math.cos(2 * math.pi * f), sizes(W, 8)),
        build("train-04-hairpin",
              turtle([("line", 75), ("arc", 7, 180), ("line", 75), ("arc", 7, 180)]),
              wave(3.5, 1.5, 1, 0.25), sizes(W, 6), start_fraction=0.05),
        build("train-05-s-curve",
              turtle([("line", 6)] + bump(9, 35) + [("line", 6), ("arc", 12, 180), ("line", 6)] +
                     bump(9, 35) + [("line", 6), ("arc", 12, 180)]),
              wave(3.0, 1.0, 2), sizes(W, 9), start_fraction=0.02),
        build("train-06-triangle",
              turtle([("line", 35), ("arc", 10, 120)] * 3),
              wave(4.0, 2.0, 3), sizes(W, 9), start_fraction=0.03),
        build("train-07-slalom",
              turtle([("line", 6)] + weave(10, 20, 1) + [("line", 6), ("arc", 14, 180),
                     ("line", 6)] + weave(10, 20, 1) + [("line", 6), ("arc", 14, 180)]),
              wave(3.0, 1.0, 1), sizes(W, 15), corridor=3.0, start_fraction=0.01),
    ],
    # Seeded random tracks (generated()): data for the perception network, and held-out tracks
    # to choose its DAgger epochs by flight without looking at the test tracks.
    "gen-train": generated("gen-train", 10, 101) + generated_tight("gen-train", 10, 303, 11),
    "gen-val": generated("gen-val", 4, 202) + generated_tight("gen-val", 2, 404, 5),
    # Generated courses (generated_courses()): more courses for the CFN to fly its own episodes
    # on, and held-out ones to choose by; the perception recipe does not use them.
    "gen-course-train": generated_courses("gen-course-train", 24, 505),
    "gen-course-val": generated_courses("gen-course-val", 8, 606),
    # An audit set of all three families, never used to choose: it checks, after a choice made
    # on gen-val and gen-course-val, whether that choice holds on tracks that took no part.
    # More of the harder family (tight turns, steep climbs), to record on only: on gen-audit
    # that family is where flights on predicted waypoints lose most (docs/training.md).
    "gen-hard-train": generated_tight("gen-hard-train", 20, 1010, 1),
    "gen-audit": generated("gen-audit", 6, 707) + generated_tight("gen-audit", 6, 808, 7) +
                 generated_courses("gen-audit", 6, 909, 13),
    # A confirmation set of all three families, made after a candidate missed the two-set rule
    # by a hair (docs/training.md, "A confirmation on new tracks"): it judges that candidate once.
    "gen-confirm": generated("gen-confirm", 10, 1212) + generated_tight("gen-confirm", 10, 1313, 11) +
                   generated_courses("gen-confirm", 10, 1414, 21),
}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    for split, tracks in TRACKS.items():
        os.makedirs(os.path.join(here, split), exist_ok=True)
        for t in tracks:
            with open(os.path.join(here, split, t["name"] + ".json"), "w") as f:
                f.write("{\n")
                f.write(f'  "format": "{t["format"]}",\n  "name": "{t["name"]}",\n')
                f.write(f'  "laps": {t["laps"]},\n  "corridor_half_width_m": {t["corridor_half_width_m"]},\n')
                f.write('  "path": [\n')
                lines = [f"    {json.dumps(p)}" for p in t["path"]]
                f.write(",\n".join(lines) + "\n  ]\n}\n")
            gates = sum(1 for p in t["path"] if "gate" in p)
            print(f"{split}/{t['name']}: {len(t['path'])} points, {gates} gates")


if __name__ == "__main__":
    main()
