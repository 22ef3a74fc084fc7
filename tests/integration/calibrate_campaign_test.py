#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""strainflow calibrate on a lab's campaign (examples/calibrate_campaign.py),
over five rigs, each with its own hardware errors and noise: every
channel's gain 2-5% off as a shunt sees it and up to 1% more a shunt
cannot see, zeros within 5 microstrain, every gage set 1.5-4 mm off the
drawing, the lever arm h where Bredt's is h - t. 80 poses under three
payloads, an EECP tracker of 0.05 mm; 8 more poses held out, inside the
fitted range. The truth is the sim's closed-form EECP.

    calibrate_campaign_test.py STRAINFLOW ROBOT.yaml WORKDIR

1. shunt + zero + tracker: every rig's held-out worst below 0.3% of the
   deflection (uncalibrated: several %);
2. the tracker alone: every rig's below 0.5%, and calibrate says what a
   zero recording, and a shunt with it, would add, each predicting less;
3. calibrate's own prediction (the worst error's median and 90% bound
   over draws of the fit's error) is honest: the truth is under 1.5 times
   its 90% bound on every rig, and more steps predict less.
"""
import os
import re
import shutil
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples"))
import calibrate_campaign as camp  # noqa: E402
import calibrate_sim as rig  # noqa: E402

exe, robot, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
rig.setup(exe, robot, work)
SEEDS, POSES, FIT = (1, 2, 3, 4, 5), 80, "gains,offsets,stations,lever_arm"


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


def predicted(c):
    m = camp.PREDICTED.search(c.stdout)
    if not m:
        fail("calibrate printed no predicted error with its spread:\n" + c.stdout)
    return float(m[1]) / 100, float(m[2]) / 100


table = []
for seed in SEEDS:
    name = camp.record_seed(seed, POSES)
    row = {}
    for steps in ("shunt,zero,tracker", "tracker"):
        errors, c = camp.calibrate_seed(name, POSES, steps, FIT, ("--cross-validate", "5"))
        if errors is None:
            fail(f"seed {seed}, {steps}: calibrate exit {c.returncode}: {c.stderr}")
        row[steps] = (max(errors), *predicted(c), c)
    if seed == SEEDS[0]:
        before, _ = rig.pipeline_errors(name + "_uncal", range(POSES, POSES + camp.N_HELD),
                                        recording=rig.w(name + ".sfrec"))
        if min(before) < 0.01:
            fail(f"uncalibrated held-out errors {before}: the rig's hardware errors should cost several %")
    table.append((seed, row))
    full, alone = row["shunt,zero,tracker"], row["tracker"]
    print(f"seed {seed}: shunt+zero+tracker worst {full[0]:.3%} (predicted {full[1]:.3%}, 90% {full[2]:.3%}); "
          f"tracker alone {alone[0]:.3%} (predicted {alone[1]:.3%}, 90% {alone[2]:.3%})")

for seed, row in table:
    full, alone = row["shunt,zero,tracker"], row["tracker"]
    if full[0] >= 0.003:
        fail(f"seed {seed}: shunt + zero + tracker, held-out worst {full[0]:.3%}: the target is below 0.3%")
    if alone[0] >= 0.005:
        fail(f"seed {seed}: tracker alone, held-out worst {alone[0]:.3%}: the target is below 0.5%")
    for steps, (worst, median, p90, _) in row.items():
        if worst > 1.5 * p90:
            fail(f"seed {seed}, {steps}: held-out worst {worst:.3%} against a predicted 90% bound of {p90:.3%}")
    if not full[1] < alone[1]:
        fail(f"seed {seed}: the full campaign predicts {full[1]:.3%}, the tracker alone {alone[1]:.3%}")
    # What the steps not taken would add: said where it narrows the
    # prediction by a tenth or more (the zero, and both; the shunt alone,
    # with the offsets still open, narrows it by about that), and less.
    out = alone[3].stdout
    for what, must in (("a zero recording (--zero", True), ("a shunt calibration (--shunt", False), ("both", True)):
        m = re.search(re.escape(what) + r"[^\n]*? predict ([\d.]+)%", out)
        if (must and not m) or (m and not float(m[1]) / 100 < 0.9 * alone[1]):
            fail(f"seed {seed}, tracker alone: expected '{what} ... would predict' below {alone[1]:.3%}:\n{out}")
    if "(--zero" in full[3].stdout or "(--shunt" in full[3].stdout:
        fail(f"seed {seed}: with both steps taken, calibrate still offers them:\n{full[3].stdout}")
worst_full = max(r["shunt,zero,tracker"][0] for _, r in table)
worst_alone = max(r["tracker"][0] for _, r in table)
print(f"over {len(SEEDS)} rigs: shunt+zero+tracker worst {worst_full:.3%}, tracker alone worst {worst_alone:.3%}")
