#!/usr/bin/python3
"""Granular column collapse, berm_sim against LIGGGHTS (scripts/bench collapse).

For each aspect ratio a = H0/R0 (bench/README.md, "Column collapse against
LIGGGHTS"):

 1. fill: N spheres, diameters uniform by count in [0.06, 0.14] m (the pile
    bench's PSD, scripts/make_pile_lattice.py), on a square lattice of spacing
    0.15 m clipped to the circle of radius R0 - (d_max/2 + jitter), layer
    upon layer from z = 0.1 m, lateral jitter +-5 mm, all from
    random.Random(seed). R0 is chosen so that the settled column has about
    the target a at a solid fraction --phi (0.55).
 2. settle (not timed): bench_collapse --wall-radius R0 lets the lattice
    fall into a 24-sided prism inscribing the circle R0, on the floor, until
    it is at rest. H0 = max(z + r) of the settled column; the measured
    a = H0 / R0 is the one reported and compared.
 3. release, timed: the settled column, with zero velocities, is released on
    the rough floor (z = 0, the particles' own material) in bench_collapse
    (K threads) and in LIGGGHTS (bench/liggghts/in.collapse, read_data of the
    same column; 1 and 2 MPI ranks, the faster kept). Both run until the
    kinetic energy per particle is below --ke-per-particle, checked every
    --check-every seconds of simulated time. Translational energy only:
    LIGGGHTS' rolling friction (EPSD2, the rolling law of berm_sim and
    model.md) leaves spin about the contact normal unresisted, and
    deposited particles keep spinning in place.
 4. the same post-processing for both final states:
      R_inf = the radius about the column axis containing 99 % of the
              particles: the 99th percentile (nearest rank) of
              sqrt(x^2 + y^2) + r over the particles,
      H_inf = max(z + r),
      runout = (R_inf - R0) / R0,  height = H_inf / R0,
    and the scaling of Lube et al. (2004, J. Fluid Mech. 508, 175-199),
    (R_inf - R0)/R0 = 1.24 a for a < 1.7 and 1.6 a^(1/2) above.

One JSON line per aspect ratio on stdout; logs on stderr and in --out.
Standard library only.
"""
import argparse
import json
import math
import os
import random
import re
import subprocess
import sys
import time

SPACING = 0.15
D_MIN = 0.06
D_MAX = 0.14
Z_FIRST = 0.1
JITTER = 0.005
DENSITY = 2600.0


def log(msg):
    print("bench collapse: " + msg, file=sys.stderr, flush=True)


def lube_runout(a):
    """(R_inf - R0)/R0 of Lube et al. (2004), axisymmetric collapse."""
    return 1.24 * a if a < 1.7 else 1.6 * math.sqrt(a)


def column_radius(diameters, aspect, phi):
    vol = sum(math.pi / 6.0 * d ** 3 for d in diameters)
    return (vol / (phi * math.pi * aspect)) ** (1.0 / 3.0)


def fill_lattice(count, seed, aspect, phi):
    rng = random.Random(seed)
    diameters = [rng.uniform(D_MIN, D_MAX) for _ in range(count)]
    r0 = column_radius(diameters, aspect, phi)
    reach = r0 - (0.5 * D_MAX + JITTER)
    if reach < 0:
        raise ValueError("column radius %.3g m is too small" % r0)
    m = int(math.floor(reach / SPACING))
    layer = [(i * SPACING, j * SPACING) for i in range(-m, m + 1) for j in range(-m, m + 1)
             if math.hypot(i * SPACING, j * SPACING) <= reach]
    out = []
    for k, d in enumerate(diameters):
        layer_no, idx = divmod(k, len(layer))
        x, y = layer[idx]
        out.append((x + rng.uniform(-JITTER, JITTER), y + rng.uniform(-JITTER, JITTER),
                    Z_FIRST + layer_no * SPACING, d))
    return out, r0


def write_xyzd(path, particles):
    with open(path, "w") as f:
        for x, y, z, d in particles:
            f.write("%.9g %.9g %.9g %.9g\n" % (x, y, z, d))


def read_xyzd(path):
    out = []
    with open(path) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                x, y, z, d = map(float, line.split()[:4])
                out.append((x, y, z, d))
    return out


def read_dump(path):
    """LIGGGHTS custom dump (id x y z radius), last snapshot -> [(x, y, z, d)]."""
    lines = open(path).read().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[start].split()[2:]
    ix, iy, iz, ir = (cols.index(c) for c in ("x", "y", "z", "radius"))
    out = []
    for l in lines[start + 1:]:
        v = l.split()
        if len(v) < len(cols):
            continue
        out.append((float(v[ix]), float(v[iy]), float(v[iz]), 2.0 * float(v[ir])))
    return out


def write_liggghts_data(path, particles, r0, top):
    half = r0 + 0.2
    with open(path, "w") as f:
        f.write("LIGGGHTS data file: berm_sim column collapse, %d particles, R0 = %.9g m\n\n" % (len(particles), r0))
        f.write("%d atoms\n\n1 atom types\n\n" % len(particles))
        f.write("%.9g %.9g xlo xhi\n%.9g %.9g ylo yhi\n%.9g %.9g zlo zhi\n\nAtoms\n\n"
                % (-half, half, -half, half, -0.05, top + 0.5))
        for i, (x, y, z, d) in enumerate(particles, 1):
            f.write("%d 1 %.9g %.9g %.9g %.9g %.9g\n" % (i, d, DENSITY, x, y, z))


def deposit(particles, r0):
    """Runout and height by the one definition used for both codes."""
    reach = sorted(math.hypot(x, y) + 0.5 * d for x, y, z, d in particles)
    k = max(0, int(math.ceil(0.99 * len(reach))) - 1)  # nearest rank
    r_inf = reach[k]
    h_inf = max(z + 0.5 * d for x, y, z, d in particles)
    return {"R_inf_m": r_inf, "H_inf_m": h_inf, "runout": (r_inf - r0) / r0, "height": h_inf / r0,
            "R_max_m": reach[-1]}


def run_json(cmd, errlog):
    log("running " + " ".join(cmd))
    with open(errlog, "w") as err:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=err, text=True)
    if p.returncode != 0:
        sys.exit("bench collapse: %s failed (stderr in %s)" % (cmd[0], errlog))
    lines = [l for l in p.stdout.splitlines() if l.startswith("{")]
    return json.loads(lines[-1])


LOOP_RE = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def run_liggghts(a, k, out, tag, data, dump):
    screen = os.path.join(out, "%s_liggghts_np%d.screen" % (tag, k))
    cmd = [a.liggghts, "-in", os.path.join(a.root, "bench/liggghts/in.collapse"),
           "-log", os.path.join(out, "%s_liggghts_np%d.log" % (tag, k)),
           "-var", "data", data, "-var", "dump", dump, "-var", "T", str(a.max_time),
           "-var", "tmin", str(a.min_time), "-var", "check", str(a.check_every),
           "-var", "ketol", str(a.ke_per_particle)]
    env = dict(os.environ)
    env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
    base = [a.mpirun, "--allow-run-as-root"]
    extra = ["--oversubscribe"] if k > (os.cpu_count() or 1) else []
    log("LIGGGHTS, %d MPI rank(s) -> %s" % (k, screen))
    t0 = time.monotonic()
    for attempt in (extra, ["--oversubscribe"]):
        with open(screen, "w") as f:
            p = subprocess.run(base + attempt + ["-np", str(k)] + cmd, stdout=f, stderr=subprocess.STDOUT,
                               cwd=out, env=env)
        text = open(screen).read()
        if p.returncode == 0 or "not enough slots" not in text or attempt:
            break
    process_wall = time.monotonic() - t0
    text = open(screen).read().splitlines()
    res = [l for l in text if l.startswith("BENCH_RESULT")]
    if p.returncode != 0 or not res:
        sys.exit("bench collapse: LIGGGHTS with %d rank(s) failed (output in %s)" % (k, screen))
    loops = [m for m in (LOOP_RE.match(l) for l in text) if m]
    v = res[-1].split()[1:]
    res = {v[i]: float(v[i + 1]) for i in range(0, len(v) - 1, 2)}
    # The last "Loop time" is the final `run 0` that writes the dump.
    wall = sum(float(m.group(1)) for m in loops)
    return {"mpi_ranks": k, "wall_s": wall, "process_wall_s": process_wall, "h_s": res["dt"],
            "sim_time_s": res["t"], "steps": int(res["steps"]), "particles": int(res["atoms"]),
            "final_kinetic_energy_j": res["ke"],
            "final_kinetic_energy_trans_j": res["ke_trans"],
            "at_rest": res["ke_trans"] / max(1, res["atoms"]) < a.ke_per_particle, "dump": dump}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--bench-collapse", required=True, help="bench_collapse binary")
    ap.add_argument("--liggghts", default="/usr/bin/liggghts")
    ap.add_argument("--mpirun", default="mpirun")
    ap.add_argument("--count", type=int, default=20000)
    ap.add_argument("--aspect", default="0.5,3", help="comma-separated target aspect ratios H0/R0")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--phi", type=float, default=0.55, help="solid fraction assumed to size R0")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--ranks", default="1 2")
    ap.add_argument("--h", type=float, default=1e-3, help="berm_sim time step [s]")
    ap.add_argument("--max-time", type=float, default=10.0)
    ap.add_argument("--min-time", type=float, default=0.2)
    ap.add_argument("--check-every", type=float, default=0.05)
    ap.add_argument("--ke-per-particle", type=float, default=1e-4)
    ap.add_argument("--out", required=True)
    ap.add_argument("--berm-only", action="store_true", help="skip LIGGGHTS")
    ap.add_argument("--reuse-settled", action="store_true", help="keep a settled column already in --out")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    out = os.path.abspath(a.out)
    ranks = [int(k) for k in a.ranks.split()]
    for aspect in [float(s) for s in a.aspect.split(",") if s.strip()]:
        tag = "collapse_%d_a%g" % (a.count, aspect)
        fill, r0 = fill_lattice(a.count, a.seed, aspect, a.phi)
        fill_path = os.path.join(out, tag + "_fill.txt")
        column_path = os.path.join(out, tag + "_column.txt")
        write_xyzd(fill_path, fill)
        top_fill = max(z + 0.5 * d for x, y, z, d in fill)
        settle = None
        if not (a.reuse_settled and os.path.exists(column_path)):
            settle = run_json([a.bench_collapse, "--input", fill_path, "--output", column_path,
                               "--wall-radius", "%.9g" % r0, "--threads", str(a.threads), "--h", str(a.h),
                               "--min-time", "%.3g" % (math.sqrt(2.0 * top_fill / 9.81) + 0.3),
                               "--sim-time", "30", "--check-every", str(a.check_every),
                               "--ke-per-particle", str(a.ke_per_particle), "--scene", tag + "_settle"],
                              os.path.join(out, tag + "_settle.stderr"))
        column = read_xyzd(column_path)
        h0 = max(z + 0.5 * d for x, y, z, d in column)
        a_meas = h0 / r0
        data_path = os.path.join(out, tag + "_column.data")
        write_liggghts_data(data_path, column, r0, h0)

        berm = run_json([a.bench_collapse, "--input", column_path, "--output", os.path.join(out, tag + "_final_berm_sim.txt"),
                         "--threads", str(a.threads), "--h", str(a.h), "--min-time", str(a.min_time),
                         "--sim-time", str(a.max_time), "--check-every", str(a.check_every),
                         "--ke-per-particle", str(a.ke_per_particle), "--scene", tag],
                        os.path.join(out, tag + "_berm_sim.stderr"))
        bd = deposit(read_xyzd(os.path.join(out, tag + "_final_berm_sim.txt")), r0)
        berm_res = {"runout": bd["runout"], "height": bd["height"], "R_inf_m": bd["R_inf_m"], "H_inf_m": bd["H_inf_m"],
                    "R_max_m": bd["R_max_m"], "wall_s": berm["wall_s"], "sim_time_s": berm["sim_time_s"],
                    "at_rest": berm["at_rest"], "h_s": berm["h_s"], "threads": berm["threads"],
                    "steps": berm["steps"], "pgs_iterations": berm["pgs_iterations"],
                    "residual": berm["residual"], "final_kinetic_energy_j": berm["final_kinetic_energy_j"],
                    "final_kinetic_energy_trans_j": berm["final_kinetic_energy_trans_j"], "max_overlap_m": berm["max_overlap_m"],
                    "peak_rss_mb": berm["peak_rss_mb"]}

        lig_res, ratio, agree, rel = None, None, None, None
        if not a.berm_only:
            runs = []
            for k in ranks:
                dump = os.path.join(out, "%s_final_liggghts_np%d.dump" % (tag, k))
                r = run_liggghts(a, k, out, tag, data_path, dump)
                d = deposit(read_dump(dump), r0)
                r.update({"runout": d["runout"], "height": d["height"], "R_inf_m": d["R_inf_m"],
                          "H_inf_m": d["H_inf_m"], "R_max_m": d["R_max_m"]})
                runs.append(r)
            best = min(runs, key=lambda r: r["wall_s"])
            lig_res = {k: best[k] for k in ("runout", "height", "R_inf_m", "H_inf_m", "R_max_m", "wall_s",
                                            "process_wall_s", "sim_time_s", "at_rest", "h_s", "mpi_ranks",
                                            "steps", "final_kinetic_energy_j", "final_kinetic_energy_trans_j")}
            lig_res["runs"] = [{k: r[k] for k in ("mpi_ranks", "wall_s", "runout", "height", "sim_time_s")}
                               for r in runs]
            ratio = best["wall_s"] / berm["wall_s"] if berm["wall_s"] > 0 else None
            rel = abs(bd["runout"] - best["runout"]) / abs(best["runout"]) if best["runout"] else None
            agree = rel is not None and rel <= 0.10
        lube = lube_runout(a_meas)
        res = {
            "scene": tag,
            "particles": len(column),
            "aspect_ratio_target": aspect,
            "aspect_ratio": a_meas,
            "R0_m": r0,
            "H0_m": h0,
            "solid_fraction_column": sum(math.pi / 6 * d ** 3 for *_, d in column) / (math.pi * r0 * r0 * h0),
            "settle": None if settle is None else {"sim_time_s": settle["sim_time_s"], "wall_s": settle["wall_s"],
                                                   "at_rest": settle["at_rest"]},
            "berm_sim": berm_res,
            "liggghts": lig_res,
            "wall_time_ratio": ratio,
            "runout_rel_diff": rel,
            "runouts_agree": agree,
            "lube2004_runout": lube,
            "berm_sim_vs_lube2004": berm_res["runout"] / lube,
            "liggghts_vs_lube2004": None if lig_res is None else lig_res["runout"] / lube,
            "ke_per_particle_j": a.ke_per_particle,
        }
        print(json.dumps(res), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
