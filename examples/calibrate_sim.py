#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""A calibration rig on the sim: recordings of held poses of an arm whose
hardware is not what its robot file draws, and the reference measurements
a lab would take of them. What docs/calibration.md's walkthrough runs,
and what tests/integration/calibrate_test.py builds on.

    /usr/bin/python3 examples/calibrate_sim.py STRAINFLOW ROBOT.yaml WORKDIR

The hardware (set here, kept from the estimator: the sim's board
parameters): per-gage gain errors up to +-5% and zero offsets up to 5
microstrain, gage sets l2_s2 and l3_s3 5 mm from the drawing, and the
tube's torsion lever arm (the robot file says h; Bredt's is h - t).

The references are independent of calibrate and of the estimator: EECP
positions are the sim's closed-form truth channels plus 0.05 mm of noise
drawn here; per-gage reference strains come from a second sim run with ideal
gages (gain 1, no offset) at the true gage positions, plus 0.1 microstrain.

Writes WORKDIR/hw.sfrec (16 poses, 0.2 s each at 10 kHz) and
WORKDIR/refs.csv (references for poses 0-11; 12-15 are left for checking).
"""
import math
import os
import random
import subprocess
import sys

import numpy as np

exe = robot = work = None  # set by setup()


def setup(strainflow, robot_file, workdir):
    global exe, robot, work
    exe, robot, work = strainflow, os.path.abspath(robot_file), workdir
    os.makedirs(work, exist_ok=True)


def w(name):
    return os.path.join(work, name)


def run(args, ok=(0,)):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode not in ok:
        sys.exit(f"{' '.join(args)}: exit {p.returncode}\n{p.stdout}\n{p.stderr}")
    return p


rng = random.Random(15)
links = {"l2": [0.10, 0.40, 0.70], "l3": [0.09, 0.36, 0.63]}
strains = [c for l in ("l2", "l3") for c in
           [f"{l}_s{s}_g{g}" for s in (1, 2, 3) for g in (1, 2, 3, 4)] +
           [f"{l}_{r}_{e}" for r in ("rp", "rn") for e in ("e0", "e45", "e90")]]
gains = {c: 1 + rng.uniform(-0.05, 0.05) for c in strains}
offsets = {c: rng.uniform(-5e-6, 5e-6) for c in strains}
# Every set and rosette at its true place (the sim would otherwise take the
# robot's, which a calibration changes): two sets 5 mm off the drawing.
true_x = {"l2_s1": 0.10, "l2_s2": 0.405, "l2_s3": 0.70, "l2_r": 0.50,
          "l3_s1": 0.09, "l3_s2": 0.36, "l3_s3": 0.625, "l3_r": 0.45}


def flow_map(d):
    return "{" + ", ".join(f"{k}: {v!r}" for k, v in d.items()) + "}"


def poses_for(payloads):
    """16 poses: shoulder, elbow, yaw, payload, payload_offset."""
    out = []
    for k in range(16):
        sh = -0.5 + 1.1 * ((k * 7) % 16) / 15
        el = -1.4 + 1.6 * ((k * 5) % 16) / 15
        yaw = -0.6 + 1.2 * k / 15
        pl = payloads[k % len(payloads)]
        off = [0.0, 0.3, -0.3][k % 3] if pl > 0 else 0.0
        out.append((sh, el, yaw, pl, off))
    return out


POSE_T = 0.2
RATE = 10000


def record(name, poses, ideal=False, hardware=None, seed=1, extra=None, read=True):
    """A sim run holding each pose POSE_T s, recorded whole (.sfrec), and
    read back (as read_csv does; read False: not). `hardware`: (gains,
    offsets, true_x), else this module's; `extra`: more of the sim's
    parameters (a dict)."""
    g_, o_, x_ = hardware or (gains, offsets, true_x)
    plist = ", ".join(f'"{a} {b} {c} {d} {e}"' for a, b, c, d, e in poses)
    hw = "" if ideal else f", gage_gain: {flow_map(g_)}, gage_offset: {flow_map(o_)}, noise: 1.0e-6, seed: {seed}"
    hw += "".join(f", {k}: {flow_map(v) if isinstance(v, dict) else repr(v)}" for k, v in (extra or {}).items())
    g = w(name + "_graph.yaml")
    open(g, "w").write(
        f"robot: {robot}\nnodes:\n"
        f"  acquire: {{plugin: sim, rate_hz: max, signal_rate_hz: {RATE}, output: strain, motion: poses, "
        f"pose_time: {POSE_T}, poses: [{plist}], station_x: {flow_map(x_)}{hw}}}\n"
        f"  rec: {{plugin: record, input: acquire, path: {w(name + '.sfrec')}}}\n")
    run([exe, "run", g, "--quiet", "--scans", str(int(len(poses) * POSE_T * RATE))])
    if not read:
        return None
    run([exe, "convert", w(name + ".sfrec"), w(name + ".csv")])
    return read_csv(w(name + ".csv"))


def read_csv(path):
    """A CSV with a header line, as a column per name (numpy's loadtxt,
    several times faster than genfromtxt on these)."""
    with open(path) as f:
        names = f.readline().strip().split(",")
    cols = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2).T
    return dict(zip(names, cols))


def pose_means(data, k, cols):
    t = data["t"]
    sel = (t >= k * POSE_T + 0.05) & (t <= (k + 1) * POSE_T - 0.01)
    return {c: float(np.mean(data[c][sel])) for c in cols}


def references(path, data, ideal, poses, use, sigma_m=5e-5, sigma_strain=1e-7, with_strains=True, seed=1):
    r = random.Random(seed)
    cols = ["pose", "t_start", "t_end", "x", "y", "z", "sigma_m"]
    if with_strains:
        cols += strains + ["sigma_strain"]
    lines = [",".join(cols)]
    for k in use:
        m = pose_means(data, k, ["true_x", "true_y", "true_z"])
        row = [f"p{k}", f"{k * POSE_T + 0.05:.4f}", f"{(k + 1) * POSE_T - 0.01:.4f}"]
        row += [repr(m[c] + r.gauss(0, sigma_m)) for c in ("true_x", "true_y", "true_z")] + [repr(sigma_m)]
        if with_strains:
            s = pose_means(ideal, k, strains)
            row += [repr(s[c] + r.gauss(0, sigma_strain)) for c in strains] + [repr(sigma_strain)]
        lines.append(",".join(row))
    open(path, "w").write("\n".join(lines) + "\n")



def pipeline_errors(name, held, calibration=None, robot_file=None, recording=None, means=None):
    """The pipeline (condition, lagrange, exact chain, and global on the
    paper's arm) on the recording, against the sim's truth: per held pose,
    |error| / |deflection|; and the run. `means(data, k, cols)`: pose k's
    means (pose_means by default)."""
    paper = robot_file is None
    g = w(name + "_graph.yaml")
    open(g, "w").write(
        f"robot: {robot_file or robot}\n" + (f"calibration: {calibration}\n" if calibration else "") +
        f"nodes:\n"
        f"  src: {{plugin: replay, path: {recording or w('hw.sfrec')}}}\n"
        f"  filter: {{plugin: condition, input: src, source: strain}}\n"
        f"  shape: {{plugin: lagrange, input: filter}}\n"
        f"  rbme: {{plugin: chain, input: shape, variant: exact}}\n" +
        ("  transform: {plugin: global, input: rbme}\n" if paper else "") +
        f"  csv: {{plugin: csv, input: {'transform' if paper else 'rbme'}, path: {w(name + '.csv')}, "
        f"extra: [true_x, true_y, true_z, true_dx, true_dy, true_dz]}}\n")
    p = run([exe, "run", g])
    d = read_csv(w(name + ".csv"))
    out = []
    for k in held:
        m = (means or pose_means)(d, k, ["x", "y", "z", "true_x", "true_y", "true_z", "true_dx", "true_dy", "true_dz"])
        err = math.dist([m["x"], m["y"], m["z"]], [m["true_x"], m["true_y"], m["true_z"]])
        out.append(err / math.hypot(m["true_dx"], m["true_dy"], m["true_dz"]))
    return out, p


FITTED, HELD = list(range(12)), list(range(12, 16))
PAYLOADS = [0.0, 20.0, 50.0, 10.0, 35.0]


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    setup(*sys.argv[1:4])
    poses = poses_for(PAYLOADS)
    hw = record("hw", poses)
    ideal = record("ideal", poses, ideal=True)
    references(w("refs.csv"), hw, ideal, poses, FITTED)
    print(f"wrote {w('hw.sfrec')} ({len(poses)} poses) and {w('refs.csv')} (poses {FITTED[0]}-{FITTED[-1]})")


if __name__ == "__main__":
    main()
