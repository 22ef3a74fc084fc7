#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""A calibration campaign as a lab runs it, on the sim, over noise seeds.

    /usr/bin/python3 examples/calibrate_campaign.py STRAINFLOW ROBOT.yaml WORKDIR \\
        [--seeds 1,2,3,4,5] [--steps shunt,zero,tracker] [--fit GROUPS] [--poses N] [--cross-validate K]

Each seed draws the rig's hardware afresh (kept from calibrate, the sim's
board parameters): every channel's gain 2-5% off (either sign) as a shunt
sees it, and each gage's gage factor up to 1% off (which no shunt sees),
its zero within 5 microstrain, every gage set 1.5-4 mm from where the
robot file draws it, the tube's torsion lever arm (h in the robot file,
h - t by Bredt), and the gage noise. The lab's steps (--steps):

- zero: the arm held straight up (no bending; the self-weight's axial
  strain is common to the four gages of a set, which the estimators
  cancel), no payload, 1 s;
- shunt: the same pose with a 100 kohm shunt across every gage (standing
  for -1.744e-3 of strain on a 350 ohm gage of gage factor 2), 1 s;
- tracker: N poses (default 80) under three payloads (20, 35 and 50 kg,
  hung on the arm's axis or 0.3 m to either side), each held 0.2 s, the
  end-effector point measured by a tracker to 0.05 mm (`payload` in the
  references); 8 more poses, inside the fitted range, are left out.

calibrate fits the poses with the priors the earlier steps give; the
pipeline with the calibration then runs on the held-out poses against the
sim's closed-form truth. Prints a line per seed (with what calibrate
predicted) and the worst held-out error over the seeds, as a % of each
pose's deflection.
"""
import argparse
import random
import re
import statistics

import calibrate_sim as rig

STRAINS = rig.strains
DRAWN = rig.links  # the robot file's gage sets
ROSETTES = {"l2_r": 0.50, "l3_r": 0.45}
PAYLOADS = [(20.0, 0.0), (35.0, 0.3), (50.0, -0.3)]
ZERO_POSE = (1.5707963267948966, 0.0, 0.0, 0.0, 0.0)  # straight up, no payload
ZERO_T = 1.0
N_HELD = 8  # poses left out of the fit, to check it on
# calibrate's prediction: the median and 90th percentile of the worst error.
PREDICTED = re.compile(r"worst ([\d.]+)% of the deflection \(median of \d+ draws of the fit's error; 90% of draws "
                       r"below ([\d.]+)%\)")
SHUNT = -1.744e-3  # 100 kohm across a 350 ohm gage of gage factor 2: -Rg / (GF (Rg + Rs))


def hardware(seed):
    """One rig: (the gains a shunt sees, the gage factors' errors it does
    not, offsets, true stations)."""
    r = random.Random(1000 + seed)
    electrical = {c: 1 + r.choice((-1, 1)) * r.uniform(0.02, 0.05) for c in STRAINS}
    gage_factor = {c: 1 + r.uniform(-0.01, 0.01) for c in STRAINS}
    offsets = {c: r.uniform(-5e-6, 5e-6) for c in STRAINS}
    x = dict(ROSETTES)
    for l, sets in DRAWN.items():
        for j, nominal in enumerate(sets):
            x[f"{l}_s{j + 1}"] = nominal + r.choice((-1, 1)) * r.uniform(1.5e-3, 4e-3)
    return electrical, gage_factor, offsets, x


def campaign_poses(n_fit, n_held=None):
    """The campaign's design (the same for every seed): n_fit poses spread
    over the workspace, then n_held inside its range. Poses that load the
    arm: link 3 no steeper than 1 rad below level (hanging straight down
    it bends little, and a % of a small deflection says little)."""
    n_held = N_HELD if n_held is None else n_held
    r = random.Random(7)
    sh, el, yaw = (-0.5, 0.6), (-1.4, 0.2), (-0.6, 0.6)

    def loads(a, b):
        return a + b >= -1.0

    out = []
    for k in range(n_fit):  # a stratified spread: each range cut in n_fit
        while True:
            a = sh[0] + (sh[1] - sh[0]) * ((k * 17) % n_fit + r.random()) / n_fit
            b = el[0] + (el[1] - el[0]) * ((k * 11) % n_fit + r.random()) / n_fit
            if loads(a, b):
                break
            k += 1
        c = yaw[0] + (yaw[1] - yaw[0]) * ((k * 7) % n_fit + r.random()) / n_fit
        out.append((a, b, c, *PAYLOADS[len(out) % 3]))
    while len(out) < n_fit + n_held:  # inside: the middle 80% of each range
        inner = [lo + (hi - lo) * (0.1 + 0.8 * r.random()) for lo, hi in (sh, el, yaw)]
        if loads(*inner[:2]):
            out.append((*inner, *PAYLOADS[(len(out) - n_fit) % 3]))
    return out


def write_references(path, data, poses, use, seed, sigma_m=5e-5):
    """The tracker's EECP per pose (the sim's truth plus its noise) and the
    payload hung there."""
    r = random.Random(2000 + seed)
    lines = ["pose,t_start,t_end,x,y,z,sigma_m,payload"]
    for k in use:
        m = rig.pose_means(data, k, ["true_x", "true_y", "true_z"])
        row = [f"p{k}", f"{k * rig.POSE_T + 0.05:.4f}", f"{(k + 1) * rig.POSE_T - 0.01:.4f}"]
        row += [repr(m[c] + r.gauss(0, sigma_m)) for c in ("true_x", "true_y", "true_z")]
        row += [repr(sigma_m), repr(poses[k][3])]
        lines.append(",".join(row))
    open(path, "w").write("\n".join(lines) + "\n")


def record_seed(seed, n_fit):
    """One rig's recordings: the poses (and their references), the zero
    pose, and the zero pose with the shunt. Returns the files' prefix."""
    electrical, gage_factor, offsets, x = hardware(seed)
    hw, sim = (electrical, offsets, x), {"gage_factor_error": gage_factor}
    poses = campaign_poses(n_fit)
    name = f"s{seed}"
    data = rig.record(name, poses, hardware=hw, seed=seed, extra=sim)
    write_references(rig.w(name + "_refs.csv"), data, poses, range(n_fit), seed)
    still = [ZERO_POSE] * int(ZERO_T / rig.POSE_T)
    rig.record(name + "_zero", still, hardware=hw, seed=seed + 500, extra=sim, read=False)
    rig.record(name + "_shunt", still, hardware=hw, seed=seed + 700, extra={**sim, "shunt_strain": SHUNT}, read=False)
    return name


def calibrate_seed(name, n_fit, steps, fit, extra_args=()):
    """calibrate on one rig's recordings with the steps named, then the
    pipeline on its held-out poses: their errors (fractions of the
    deflection, None if calibrate refused) and calibrate's run."""
    out = rig.w(f"{name}_{steps.replace(',', '_')}.yaml")
    args = [rig.exe, "calibrate", "--robot", rig.robot, "--recording", rig.w(name + ".sfrec"),
            "--references", rig.w(name + "_refs.csv"), "--fit", fit, "--out", out, *extra_args]
    if "zero" in steps:
        args += ["--zero", rig.w(name + "_zero.sfrec")]
    if "shunt" in steps:
        args += ["--shunt", rig.w(name + "_shunt.sfrec"), "--shunt-strain", repr(SHUNT)]
    c = rig.run(args, ok=(0, 1, 2))
    if c.returncode != 0:
        return None, c
    held = range(n_fit, n_fit + N_HELD)
    errors, _ = rig.pipeline_errors(out[:-5], held, out, recording=rig.w(name + ".sfrec"))
    return errors, c


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("strainflow")
    ap.add_argument("robot")
    ap.add_argument("workdir")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--steps", default="shunt,zero,tracker")
    ap.add_argument("--fit", default="gains,offsets,stations,lever_arm")
    ap.add_argument("--poses", type=int, default=80)
    ap.add_argument("--cross-validate", type=int, default=5, help="calibrate's folds (0: leave one pose out)")
    a = ap.parse_args()
    rig.setup(a.strainflow, a.robot, a.workdir)
    worst = []
    for seed in (int(s) for s in a.seeds.split(",")):
        folds = ("--cross-validate", str(a.cross_validate)) if a.cross_validate else ()
        errors, c = calibrate_seed(record_seed(seed, a.poses), a.poses, a.steps, a.fit, folds)
        if errors is None:
            print(f"seed {seed}: calibrate exit {c.returncode}: {c.stderr.strip().splitlines()[-1]}")
            continue
        pred = PREDICTED.search(c.stdout)
        print(f"seed {seed}: held-out worst {max(errors):.3%}, median {statistics.median(errors):.3%}; calibrate "
              f"predicted {pred[1]}% (90% below {pred[2]}%)")
        worst.append(max(errors))
    if worst:
        print(f"{a.steps}, {a.poses} poses, --fit {a.fit}: over {len(worst)} seeds the held-out worst is "
              f"{max(worst):.3%} (median of the seeds' worst {statistics.median(worst):.3%})")


if __name__ == "__main__":
    main()
