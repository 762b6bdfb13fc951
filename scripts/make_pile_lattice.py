#!/usr/bin/python3
"""Deterministic particle lattice for the pile benchmark (bench/README.md).

N spheres, diameters uniform by count in [D_MIN, D_MAX] (0.06..0.14 m), centred
on a cubic lattice of spacing 0.15 m inside an open box with floor [0, L]^2 at
z = 0; the first layer's centres are at z = 0.1 m, each centre gets a uniform
lateral jitter of +-0.005 m so the pile does not stay a perfect lattice. Layers
are filled row by row; the top layer may be partial. Everything comes from
random.Random(seed), so (N, seed, L) fixes the file exactly.

  make_pile_lattice.py --count N [--seed S] [--box-side L] --out pile.txt
                       [--liggghts-data pile.data] [--density 2600] [--json]

  --out FILE            `x y z diameter` per line (SI, metres): bench_pile --input
  --liggghts-data FILE  LIGGGHTS read_data file for atom_style sphere
                        (Atoms: id type diameter density x y z), box bounds set
                        slightly outside the walls and above the top layer
  --json                print a one-line JSON summary (count, box side, layers,
                        lattice top, box bounds) on stdout

Default L: 3 m for 20,000 particles, 3*sqrt(N/20000) m otherwise.
Standard library only (runs with /usr/bin/python3, no numpy).
"""
import argparse
import json
import math
import random
import sys

SPACING = 0.15   # lattice spacing [m]
D_MIN = 0.06     # smallest diameter [m]
D_MAX = 0.14     # largest diameter [m]
Z_FIRST = 0.1    # centre height of the first layer [m]
JITTER = 0.005   # lateral jitter half-width [m]


def default_box_side(count):
    return 3.0 * math.sqrt(count / 20000.0)


def lattice(count, seed, box_side):
    """Return (particles, info): particles = [(x, y, z, d)], info = dict."""
    rng = random.Random(seed)
    # Lattice points must keep the largest jittered sphere inside the walls.
    reach = 0.5 * D_MAX + JITTER
    n_side = int(math.floor((box_side - 2.0 * reach) / SPACING + 1e-9)) + 1
    if n_side < 1 or box_side < 2.0 * reach:
        raise ValueError("box side %g m is too small for the lattice" % box_side)
    x0 = 0.5 * (box_side - (n_side - 1) * SPACING)  # centre the lattice
    per_layer = n_side * n_side
    layers = (count + per_layer - 1) // per_layer
    out = []
    for i in range(count):
        k, rem = divmod(i, per_layer)
        a, b = divmod(rem, n_side)
        d = rng.uniform(D_MIN, D_MAX)
        x = x0 + a * SPACING + rng.uniform(-JITTER, JITTER)
        y = x0 + b * SPACING + rng.uniform(-JITTER, JITTER)
        z = Z_FIRST + k * SPACING
        out.append((x, y, z, d))
    top = max(p[2] + 0.5 * p[3] for p in out) if out else 0.0
    margin = 0.05
    info = {
        "particles": count,
        "seed": seed,
        "box_side_m": box_side,
        "lattice_per_side": n_side,
        "per_layer": per_layer,
        "layers": layers,
        "lattice_top_m": top,
        "d_min_m": min(p[3] for p in out) if out else 0.0,
        "d_max_m": max(p[3] for p in out) if out else 0.0,
        # LIGGGHTS simulation box (boundary f f f): a little outside the walls.
        "xlo": -margin, "xhi": box_side + margin,
        "zlo": -margin, "zhi": top + 0.5,
    }
    return out, info


def write_xyzd(path, particles):
    with open(path, "w") as f:
        for x, y, z, d in particles:
            f.write("%.9g %.9g %.9g %.9g\n" % (x, y, z, d))


def write_liggghts_data(path, particles, info, density):
    with open(path, "w") as f:
        f.write("LIGGGHTS data file: berm_sim pile benchmark, %d particles, seed %d, L = %.9g m\n\n"
                % (info["particles"], info["seed"], info["box_side_m"]))
        f.write("%d atoms\n\n1 atom types\n\n" % len(particles))
        f.write("%.9g %.9g xlo xhi\n" % (info["xlo"], info["xhi"]))
        f.write("%.9g %.9g ylo yhi\n" % (info["xlo"], info["xhi"]))
        f.write("%.9g %.9g zlo zhi\n\n" % (info["zlo"], info["zhi"]))
        f.write("Atoms\n\n")
        for i, (x, y, z, d) in enumerate(particles, 1):
            f.write("%d 1 %.9g %.9g %.9g %.9g %.9g\n" % (i, d, density, x, y, z))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--box-side", type=float, default=None)
    ap.add_argument("--density", type=float, default=2600.0)
    ap.add_argument("--out", help="x y z d file")
    ap.add_argument("--liggghts-data", help="LIGGGHTS read_data file")
    ap.add_argument("--json", action="store_true", help="print a JSON summary line")
    a = ap.parse_args(argv)
    if a.count < 1:
        ap.error("--count must be positive")
    box = a.box_side if a.box_side else default_box_side(a.count)
    try:
        particles, info = lattice(a.count, a.seed, box)
    except ValueError as e:
        ap.error(str(e))
    if a.out:
        write_xyzd(a.out, particles)
    if a.liggghts_data:
        write_liggghts_data(a.liggghts_data, particles, info, a.density)
    if a.json or not (a.out or a.liggghts_data):
        print(json.dumps(info))
    return 0


if __name__ == "__main__":
    sys.exit(main())
