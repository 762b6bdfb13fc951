#!/usr/bin/python3
"""`scripts/bench scenario`: the study's own scenes timed end to end (issue #10).

  (c) berm_tri_H2_L30   the generation of the Tri H 2 m, 30 m berm
  (a) s2_tri_H2_30kmh   S2 head-on into it at 30 km/h, from the saved berm file
  (b) back_analysis     the back analysis, from a saved berm file (generated
                        first if missing; that generation is not timed here)

Each prints one JSON line: scene, particles, wall_s, wall_s_per_sim_s,
mean_sweeps, max_residual_during_impact, peak_rss_mb (of the berm_sim process,
/usr/bin/time -v), and the answer (stopped, passed_c1, passed_c2, the stopping
position, climb; batter angles for a generation), so that a speed-up that
changes the answer is seen at once. Called by scripts/bench (its --help).
"""
import argparse
import json
import os
import re
import subprocess
import sys


def log(msg):
    print("bench: " + msg, file=sys.stderr, flush=True)


def timed(cmd, errlog):
    """Runs cmd under /usr/bin/time -v; returns (stdout, peak RSS MB)."""
    log("running " + " ".join(cmd))
    with open(errlog, "w") as err:
        p = subprocess.run(["/usr/bin/time", "-v"] + cmd, stdout=subprocess.PIPE, stderr=err, text=True)
    text = open(errlog).read()
    if p.returncode not in (0, 1):  # 1: a validation's check failed, the figures are still there
        sys.exit("bench: %s failed with status %d (stderr in %s)" % (cmd[1], p.returncode, errlog))
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    return p.stdout, (int(m.group(1)) / 1024.0 if m else None)


def last_json(text):
    lines = [l for l in text.splitlines() if l.startswith("{")]
    if not lines:
        sys.exit("bench: no JSON line in the output")
    return json.loads(lines[-1])


def main():
    ap = argparse.ArgumentParser(prog="scripts/bench scenario")
    ap.add_argument("--berm-sim", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--psd-scale", type=float, default=1.0)
    ap.add_argument("--length", type=float, default=30.0)
    ap.add_argument("--max-time", type=float, default=20.0)
    ap.add_argument("--only", default="c,a,b")
    ap.add_argument("--active-set", default=None, help="berm_sim's --active-set for (a) and (b)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    only = a.only.split(",")
    bad = [x for x in only if x not in ("a", "b", "c")]
    if bad:
        sys.exit("bench: --only takes a, b, c, got %s" % ",".join(bad))
    tag = "L%g_p%g" % (a.length, a.psd_scale)
    tri = os.path.join(a.out, "tri_H2_%s.berm" % tag)
    ba = os.path.join(a.out, "back_analysis_%s.berm" % tag)
    common = ["--psd-scale", "%g" % a.psd_scale, "--length", "%g" % a.length, "--threads", str(a.threads)]
    active = [] if a.active_set is None else ["--active-set", a.active_set]

    if "c" in only or ("a" in only and not os.path.exists(tri)):
        out, rss = timed([a.berm_sim, "validate", "berm-relax", "--geometry", "Tri", "--height", "2", "--save", tri] + common,
                         os.path.join(a.out, "berm_tri.log"))
        j = last_json(out)
        sim = j["fill_s"] + j["relax_s"]
        print(json.dumps({"scene": "berm_tri_H2_%s" % tag, "particles": j["particles"], "wall_s": j["wall_s"],
                          "wall_s_per_sim_s": j["wall_s"] / sim if sim > 0 else None, "sim_s": sim,
                          "mean_sweeps": None, "max_residual_during_impact": None, "peak_rss_mb": rss,
                          "batter_deg_left": j["batter_deg_left"], "batter_deg_right": j["batter_deg_right"],
                          "packing_fraction": j["packing_fraction"], "threads": a.threads}), flush=True)

    if "a" in only:
        out, rss = timed([a.berm_sim, "run", "--scenario", "S2", "--berm-file", tri, "--speed-kmh", "30", "--threads",
                          str(a.threads), "--max-time", "%g" % a.max_time, "--json", "--out", os.path.join(a.out, "s2")] + active,
                         os.path.join(a.out, "s2.log"))
        j = last_json(out)
        prof = j["profile"]
        print(json.dumps({"scene": "s2_tri_H2_30kmh_%s" % tag, "particles": j["particles"], "wall_s": j["wall_s"],
                          "wall_s_per_sim_s": prof["stepped_s"] / j["stop_time_s"], "sim_s": j["stop_time_s"],
                          "mean_sweeps": j["mean_sweeps"], "max_residual_during_impact": j["max_residual_during_impact"],
                          "peak_rss_mb": rss, "stopped": j["stopped"], "passed_c1": j["passed_c1"],
                          "passed_c2": j["passed_c2"], "stop_position_m": j["max_wheel_pos_m"],
                          "climb_m": j["max_climb_m"], "end_reason": j["end_reason"], "active_set": j["active_set"],
                          "profile": prof,
                          "threads": a.threads}), flush=True)

    if "b" in only:
        if not os.path.exists(ba):
            log("generating the back analysis' berm (not timed): " + ba)
            timed([a.berm_sim, "validate", "berm-relax", "--geometry", "BackAnalysis", "--save", ba] + common,
                  os.path.join(a.out, "berm_back_analysis.log"))
        out, rss = timed([a.berm_sim, "validate", "back-analysis", "--berm-file", ba, "--threads", str(a.threads)] + active,
                         os.path.join(a.out, "back_analysis.log"))
        j = last_json(out)
        print(json.dumps({"scene": "back_analysis_%s" % tag, "particles": j["particles"], "wall_s": j["wall_s"],
                          "wall_s_per_sim_s": j["wall_s"] / j["stop_time_s"] if j["stop_time_s"] > 0 else None,
                          "sim_s": j["stop_time_s"], "mean_sweeps": j["mean_sweeps"],
                          "max_residual_during_impact": j["max_residual_during_impact"], "peak_rss_mb": rss,
                          "stopped": j["stopped"], "climb_m_left": j["climb_m_left"],
                          "climb_m_right": j["climb_m_right"], "disp_m_left": j["disp_m_left"],
                          "disp_m_right": j["disp_m_right"], "pass": j["pass"], "active_set": j["active_set"],
                          "threads": a.threads}), flush=True)


if __name__ == "__main__":
    main()
