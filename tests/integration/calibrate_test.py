#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""strainflow calibrate against the sim, whose hardware is set here and kept
from the estimator: per-gage gain errors (up to +-5%) and zero offsets, two
gage sets 5 mm from where the robot file draws them, and the tube's torsion
lever arm (the robot file's h; Bredt's is h - t).

    calibrate_test.py STRAINFLOW ROBOT_DIR WORKDIR

The references are independent of calibrate and of the estimator: EECP
positions are the sim's closed-form truth channels plus 0.05 mm of noise
drawn here; per-gage reference strains come from a second sim run with
ideal gages (gain 1, no offset) at the true gage positions, plus noise.

1. 12 poses fitted with --fit gains,offsets,stations,lever_arm, every
   parameter with its prior (the drawing's +-5 mm for a station): each
   fitted gain within 0.5% of the sim's, each station within 3 standard
   errors of where the sim put it, the lever arm near h - t; on 4 held-out
   poses, the pipeline with the calibration (graph key calibration:) is
   within 0.5% of the deflection, and within what calibrate predicts,
   where without it the error is several %.
2. Standard errors are reported and the leave-one-pose-out error agrees
   with what the stated uncertainty predicts.
3. One payload for every pose with --fit stations: the stations the poses
   leave near their priors are named with advice; too few poses are
   refused (exit 2) saying how many are needed.
4. A calibration with a wrong channel name, or fitted to another robot
   file, is refused at its line naming the key (exit 2).
5. Recordings made under a calibration carry it and its hash; the summary
   names it.
"""
import hashlib
import os
import random
import re
import shutil
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples"))
import calibrate_sim as rig  # noqa: E402
from calibrate_sim import gains, links, poses_for, record, references, run, strains, true_x, w  # noqa: E402

exe, robots, work = sys.argv[1:4]
robot = os.path.abspath(os.path.join(robots, "unlv_three_link.yaml"))
shutil.rmtree(work, ignore_errors=True)
rig.setup(exe, robot, work)


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


def calibrate(refs, fit, out, rec="hw.sfrec", ok=(0,), extra=()):
    return run([exe, "calibrate", "--robot", robot, "--recording", w(rec), "--references", refs, "--fit", fit,
                "--out", out, *extra], ok=ok)


def read_cal(path):
    """The calibration's channels, geometry and held list (a YAML subset, read here by regex)."""
    text = open(path).read()
    ch = {m[0]: (float(m[1]), float(m[2])) for m in
          re.findall(r"^  (l[23]_\w+): \{gain: ([-+.\deE]+), gain_se: ([-+.\deE]+)", text, re.M)}
    return text, ch


# --- 1 and 2: the full fit ------------------------------------------------
poses = poses_for(rig.PAYLOADS)
fitted_poses, held_poses = rig.FITTED, rig.HELD
hw = record("hw", poses)
ideal = record("ideal", poses, ideal=True)
references(w("refs.csv"), hw, ideal, poses, fitted_poses)
c = calibrate(w("refs.csv"), "gains,offsets,stations,lever_arm", w("cal.yaml"),
              extra=("--plot", w("report.png")))
print(c.stdout)
text, ch = read_cal(w("cal.yaml"))
if len(ch) != len(strains):
    fail(f"cal.yaml: {len(ch)} channel gains, expected {len(strains)}")
# A fitted gain is the correction: 1 / the gage's sensitivity.
worst = max(abs(ch[c][0] * gains[c] - 1) for c in strains)
if worst > 0.005:
    bad = max(strains, key=lambda c: abs(ch[c][0] * gains[c] - 1))
    fail(f"fitted gain of {bad}: {ch[bad][0]:.5f}, the sim's gage reads {gains[bad]:.5f} times the strain "
         f"({worst:.2%} off its reciprocal)")
ses = [ch[c][1] for c in strains]
if not all(0 < s < 0.005 for s in ses):
    fail(f"gain standard errors not reported sensibly: {min(ses)}..{max(ses)}")
# Stations: a 5 mm error moves the EECP by ~0.15% of the deflection under
# the quadratic fit, below these references' noise, so the poses narrow
# their +-5 mm priors little (those are named); each is fitted within 3
# standard errors of the truth, and no standard error exceeds its prior's.
geo = {l: re.search(l + r": \{gage_sets: \[([^\]]+)\], gage_sets_se: \[([^\]]+)\]", text) for l in ("l2", "l3")}
if not all(geo.values()):
    fail("cal.yaml has no geometry for l2 and l3:\n" + text)
held_names = re.findall(r"^  (l[23]_s\d) station: the poses narrow its", c.stdout, re.M)
for l in ("l2", "l3"):
    xs = [float(v) for v in geo[l][1].split(",")]
    ses = [float(v) for v in geo[l][2].split(",")]
    for j, (x, se) in enumerate(zip(xs, ses)):
        name, true = f"{l}_s{j + 1}", true_x[f"{l}_s{j + 1}"]
        if not (0 < se <= 0.005 and abs(x - true) < 3 * se):
            fail(f"{name} fitted {x} +- {se}, the sim's {true} (prior {links[l][j]} +- 0.005)")
m = re.search(r"l2: \{.*torsion_depth: ([-+.\deE]+)", text)
td = float(m[1])
if abs(td - (0.0508 - 0.003175)) > 0.5e-3:
    fail(f"fitted torsion lever arm of l2 {td}: Bredt's is h - t = {0.0508 - 0.003175}")
if "l3 torsion lever arm" not in c.stdout or "no reference here sees it (the twist of l3" not in c.stdout:
    fail("link 3's twist does not move the EECP (end effector on its axis): its lever arm should be held, saying so")
if not os.path.getsize(w("report.png")) > 10000 or open(w("report.png"), "rb").read(4) != b"\x89PNG":
    fail("report.png is no PNG plot")
print(f"fit: worst gain {worst:.3%} off the sim's; stations near their priors {held_names}; l2 lever arm "
      f"{td * 1e3:.3f} mm (h - t 47.625)")

# The pipeline, with and without it, on the held-out poses.
before, _ = rig.pipeline_errors("uncal", held_poses)
after, p = rig.pipeline_errors("cal", held_poses, calibration=w("cal.yaml"))
print("held-out errors before", before, "after", after)
if min(before) < 0.01:
    fail(f"uncalibrated held-out errors {before}: the sim's hardware errors should cost several %")
pred = re.search(r"worst ([\d.]+)% of the deflection \(median of \d+ draws of the fit's error; 90% of draws below "
                 r"([\d.]+)%\)", c.stdout)
if not pred:
    fail("no predicted error with its spread:\n" + c.stdout)
if max(after) > 0.005 or max(after) > float(pred[2]) / 100:
    fail(f"calibrated held-out errors {after}: above 0.5% of the deflection or the 90% bound calibrate predicts "
         f"({pred[2]}%)")
digest = hashlib.sha256(open(w("cal.yaml"), "rb").read()).hexdigest()
if f"calibration: {w('cal.yaml')} (sha256 {digest})" not in p.stdout:
    fail("the run's summary does not name the calibration in force:\n" + p.stdout)
print(f"held-out EECP error: uncalibrated {max(before):.2%} worst ({min(before):.2%} best), calibrated {max(after):.3%} worst")

# Finer references (1 um, a laser tracker's) determine more of the stations:
# fewer near their priors, and a held-out error below the 0.05 mm references'.
references(w("refs_fine.csv"), hw, ideal, poses, fitted_poses, sigma_m=1e-6)
cf = calibrate(w("refs_fine.csv"), "gains,offsets,stations,lever_arm", w("fine.yaml"))
held_fine = re.findall(r"^  (l[23]_s\d) station: the poses narrow its", cf.stdout, re.M)
fine, _ = rig.pipeline_errors("fine", held_poses, calibration=w("fine.yaml"))
if not (len(held_fine) < len(held_names) and max(fine) < 0.7 * max(after)):
    fail(f"1 um references: stations near priors {held_fine} (0.05 mm: {held_names}), held-out {fine} "
         f"(0.05 mm: {after})")
print(f"1 um references: stations near their priors {held_fine}; held-out error {max(fine):.3%} worst")

# 2. Cross-validation against the stated uncertainty.
cv = re.search(r"leave-one-pose-out ([\d.]+) mm \(the stated uncertainty and the fit's covariance predict ([\d.]+) mm\)",
               c.stdout)
if not cv:
    fail("no cross-validation line:\n" + c.stdout)
cv_mm, pred_mm = float(cv[1]), float(cv[2])
if not 0.5 < cv_mm / pred_mm < 2:
    fail(f"cross-validation {cv_mm} mm against {pred_mm} mm predicted: inconsistent with the stated uncertainty")
print(f"cross-validation RMS {cv_mm} mm, predicted {pred_mm} mm from the stated 0.05 mm")

# --- 3. What one payload cannot determine; too few poses ---------------------
one = poses_for([10.0])
one = [(a, b, c, d, 0.0) for a, b, c, d, e in one]
hw1 = record("one", one)
references(w("refs1.csv"), hw1, None, one, range(12), with_strains=False)
c = calibrate(w("refs1.csv"), "stations", w("cal1.yaml"), rec="one.sfrec")
held = re.findall(r"^  (l[23]_s\d) station: the poses narrow its", c.stdout, re.M)
if len(held) < 2 or not any(h.startswith("l3") for h in held):
    fail("one payload: expected link 3's stations named as left near their priors:\n" + c.stdout)
if c.stdout.count("to determine it:") != len(held) or "other payloads" not in c.stdout:
    fail("one payload: no advice on which poses would determine the stations:\n" + c.stdout)
if "at_prior:\n  - {parameter:" not in open(w("cal1.yaml")).read():
    fail("cal1.yaml does not list the parameters left near their priors")
print(f"one payload: near their priors {held}, with the advice printed")
references(w("refs2.csv"), hw1, None, one, range(2), with_strains=False)
c = calibrate(w("refs2.csv"), "stations", w("cal2.yaml"), rec="one.sfrec", ok=(2,))
if "needs at least 3 poses" not in c.stderr:
    fail("too few poses: no refusal saying how many are needed: " + c.stderr)
print("too few poses:", c.stderr.strip().splitlines()[-1])

# Hostile references: each refused before any fit (exit 2), naming the line
# and column.
refs = open(w("refs1.csv")).read().splitlines()
for name, text, want in [
        ("unknown column", refs[0].replace("sigma_m", "sigma_mm") + "\n" + refs[1] + "\n", "unknown column 'sigma_mm'"),
        ("text in a number", refs[0] + "\n" + re.sub(r",([-\d.e]+),", ",abc,", refs[1], count=1) + "\n", "is not a finite number"),
        ("no scans in range", refs[0] + "\n" + re.sub(r"^p0,[^,]+,[^,]+,", "p0,900,901,", refs[1]) + "\n", "no scans of"),
        ("no uncertainty", refs[0] + "\n" + refs[1].rsplit(",", 1)[0] + ",\n", "stated uncertainty"),
        ("pose twice", refs[0] + "\n" + refs[1] + "\n" + refs[1] + "\n", "named twice"),
        ("negative payload", refs[0] + ",payload\n" + refs[1] + ",-5\n", "-5 is outside 0..1e5 kg"),
        ("payload in grams", refs[0] + ",payload\n" + refs[1] + ",35000000\n", "is outside 0..1e5 kg"),
        ("payload not a number", refs[0] + ",payload\n" + refs[1] + ",35kg\n", "'35kg' is not a finite number")]:
    open(w("hostile.csv"), "w").write(text)
    c = calibrate(w("hostile.csv"), "stations", w("never.yaml"), rec="one.sfrec", ok=(2,))
    if want not in c.stderr or "hostile.csv" not in c.stderr or os.path.exists(w("never.yaml")):
        fail(f"{name}: expected a refusal saying '{want}' naming the file: {c.stderr}")
c = calibrate(w("refs1.csv"), "stations", w("no/such/folder/cal.yaml"), rec="one.sfrec", ok=(2,))
if "--out" not in c.stderr or "does not exist" not in c.stderr:
    fail("--out into a missing folder: expected a refusal before the fit: " + c.stderr)
c = calibrate(w("refs1.csv"), "gainz", w("never.yaml"), rec="one.sfrec", ok=(2,))
if "did you mean 'gains'" not in c.stderr:
    fail("--fit gainz: " + c.stderr)
# The campaign's options: a zero recording (the arm straight up, no
# payload) and a shunt across every gage at the same pose.
ZERO = [(1.5707963267948966, 0.0, 0.0, 0.0, 0.0)] * 5
record("zero", ZERO, read=False)
shifted = dict(rig.offsets, l2_s1_g1=rig.offsets["l2_s1_g1"] + 2e-5)  # a zero from another day
record("zero_shifted", ZERO, hardware=(gains, shifted, true_x), read=False)
record("shunt", ZERO, extra={"shunt_strain": -1.744e-3}, read=False)
for args, want in [(["--zero", w("nothing.sfrec")], "nothing.sfrec"),
                   (["--shunt", w("shunt.sfrec"), "--shunt-strain", "-1.744e-3"], "--shunt needs --zero"),
                   (["--zero", w("zero.sfrec"), "--shunt", w("shunt.sfrec"), "--shunt-strain", "0"], "--shunt-strain"),
                   (["--zero", w("zero.sfrec"), "--shunt", w("shunt.sfrec"), "--shunt-strain", "lots"], "--shunt-strain"),
                   (["--zero", w("zero.sfrec"), "--shunt", w("zero.sfrec"), "--shunt-strain", "-1.744e-3"],
                    "no channel's gain is that far off"),
                   (["--zero", w("zero.sfrec"), "--out", w("zero.sfrec")], "--out"),
                   (["--tolerance", "stations=-1"], "--tolerance stations"),
                   (["--tolerance", "statoins=0.002"], "did you mean 'stations'"),
                   (["--tolerance", "stations"], "GROUP=SIGMA"),
                   (["--cross-validate", "1"], "--cross-validate"),
                   (["--cross-validate", "13"], "more folds than the 12 poses")]:
    c = calibrate(w("refs.csv"), "gains,offsets", w("never.yaml"), ok=(2,), extra=args)
    if want not in c.stderr or os.path.exists(w("never.yaml")):
        fail(f"calibrate {' '.join(args)}: expected a refusal saying '{want}': {c.stderr}")
c = calibrate(w("refs1.csv"), "stations", w("never.yaml"), rec="one.sfrec", ok=(2,), extra=("--zero", w("zero.sfrec")))
if "a zero recording gives the offsets" not in c.stderr:
    fail("--zero with no offsets to fit: " + c.stderr)
# A zero the poses contradict (one gage's offset 20 microstrain off what the
# reference strains say): refused naming it, nothing written (exit 1).
c = calibrate(w("refs.csv"), "gains,offsets", w("never.yaml"), ok=(1,), extra=("--zero", w("zero_shifted.sfrec")))
if "l2_s1_g1 offset" not in c.stderr or "--zero" not in c.stderr or os.path.exists(w("never.yaml")):
    fail("a zero recording the poses contradict: expected a refusal naming l2_s1_g1's offset: " + c.stderr)
c = calibrate(w("refs.csv"), "gains,offsets", w("zero_cal.yaml"), extra=("--zero", w("zero.sfrec")))
zt = open(w("zero_cal.yaml")).read()
if f"zero: {{file: \"{w('zero.sfrec')}\", sha256: {hashlib.sha256(open(w('zero.sfrec'), 'rb').read()).hexdigest()}}}" \
        not in zt:
    fail("a calibration from a zero recording does not name it with its SHA-256:\n" + zt[:1200])
# The zero pose is not free of strain: the arm's own weight compresses each
# link, W / (E A) with W what hangs above the station (the estimators do not
# see it, reference strains do). calibrate finds it; by hand here.
g_, rho, E, EE = 9.81, 7850.0, 200e9, 2.0  # the robot file's material, the sim's end-effector mass
area = 0.0508 ** 2 - (0.0508 - 2 * 0.003175) ** 2
per_m = rho * area * g_
for name, x, length, above in [("l2_s1", 0.10, 1.0, per_m * 0.9 + EE * g_), ("l2_s3", 0.70, 1.0, per_m * 0.9 + EE * g_),
                               ("l3_s1", 0.09, 0.9, EE * g_), ("l3_rosettes", 0.45, 0.9, EE * g_)]:
    m = re.search(rf"fitted: {name} axial strain at the zero pose ([-+.\deE]+) m/m \+- ([-+.\deE]+)", c.stdout)
    want = -(per_m * (length - x) + above) / (E * area)
    if not m or abs(float(m[1]) - want) > 3 * float(m[2]):
        fail(f"{name}: the zero pose's axial strain {m[1] if m else None} +- {m[2] if m else None}, by hand {want:.4g}")
    # Its prior: what the URDF's masses give (the beams'; the sim's end
    # effector's 2 kg is no URDF mass), by hand.
    p = re.search(rf"fitted: {name} axial strain at the zero pose .*\(prior ([-+.\deE]+) \+- [-+.\deE]+, ([^)]*)\)",
                  c.stdout)
    urdf = -(per_m * (length - x) + above - EE * g_) / (E * area)
    if not p or abs(float(p[1]) - urdf) > 1e-5 * abs(urdf) or "URDF's masses" not in p[2]:
        fail(f"{name}: the zero pose's prior {p[1] if p else None} ({p[2] if p else None}), by hand {urdf:.6g}")
print("hostile references and options refused, naming the line or option; a contradicting zero refused; "
      "the zero pose's axial strain as W / (E A), its prior from the URDF's masses")

# --- 4. Damaged calibrations ---------------------------------------------------
def refused(text, key):
    path = w("bad.yaml")
    open(path, "w").write(text)
    g = w("bad_graph.yaml")
    open(g, "w").write(f"robot: {robot}\ncalibration: {path}\nnodes:\n"
                       f"  src: {{plugin: replay, path: {w('hw.sfrec')}}}\n"
                       f"  filter: {{plugin: condition, input: src, source: strain}}\n"
                       f"  out: {{plugin: null, input: filter}}\n")
    r = run([exe, "validate", g], ok=(2,))
    if not re.search(re.escape(path) + r":\d+:\d+: " + re.escape(key), r.stderr):
        fail(f"bad calibration: expected a refusal at {key} with its line: {r.stderr}")
    return r.stderr.strip()


good = open(w("cal.yaml")).read()
print("wrong channel:", refused(good.replace("  l3_rn_e90:", "  l3_rn_e91:"), "channels.l3_rn_e91"))
other = hashlib.sha256(b"another robot").hexdigest()
print("other robot:", refused(re.sub(r"sha256: [0-9a-f]{64}\}\ninputs", f"sha256: {other}}}\ninputs", good), "robot.sha256")[:160])

# --- 5. A recording made under the calibration carries it ----------------------
g = w("rec_cal.yaml")
open(g, "w").write(f"robot: {robot}\ncalibration: {w('cal.yaml')}\nnodes:\n"
                   f"  src: {{plugin: replay, path: {w('hw.sfrec')}}}\n"
                   f"  filter: {{plugin: condition, input: src, source: strain}}\n"
                   f"  rec: {{plugin: record, input: filter, path: {w('under_cal.sfrec')}}}\n")
run([exe, "run", g, "--quiet", "--scans", "1000"])
head = open(w("under_cal.sfrec"), "rb").read(400000)
if f"sha256: {digest}".encode() not in head or b"strainflow_calibration: 1" not in head:
    fail("a recording made under the calibration does not carry it and its hash")
print("recording header carries the calibration and its SHA-256")

# --- 6. Any arm: the planar two-link arm from its URDF ---------------------------
# sim_arm holds 16 poses; the board's hardware is made here from its ideal
# scans: every gage's gain off by up to +-5% and a zero offset, and the two
# encoders reading 4 and -6 mrad off. References: the sim's closed-form EECP
# plus 0.05 mm of noise, and the ideal strains plus 0.1 microstrain.
planar = os.path.abspath(os.path.join(robots, "planar_two_link.yaml"))
prng = random.Random(22)
APOSE_T, ARATE, NPOSES = 0.1, 10000, 16
aposes = [f"{prng.uniform(-0.8, 0.8):.4f} {prng.uniform(-1.2, 1.2):.4f} {prng.choice([1, 3, 5])}"
          for _ in range(NPOSES)]
g = w("any_sim.yaml")
open(g, "w").write(f"robot: {planar}\nnodes:\n"
                   f"  acquire: {{plugin: sim_arm, rate_hz: {ARATE}, motion: poses, pose_time: {APOSE_T}, "
                   f"poses: [{', '.join(repr(p) for p in aposes)}], payload_offset: [0, 0.05, 0], noise: 1.0e-7}}\n"
                   f"  csv: {{plugin: csv, input: acquire, format: scan, path: {w('any_ideal.csv')}}}\n")
run([exe, "run", g, "--quiet", "--scans", str(int(NPOSES * APOSE_T * ARATE))])
lines = open(w("any_ideal.csv")).read().splitlines()
head = lines[0].split(",")
astrains = [c for c in head if re.fullmatch(r"(upper|fore)_(s\d_g\d|r[pn]_e\d+)", c)]
again = {c: 1 + prng.uniform(-0.05, 0.05) for c in astrains}
aoffset = {c: prng.uniform(-5e-6, 5e-6) for c in astrains}
enc = {"shoulder": 0.004, "elbow": -0.006}
col = {c: k for k, c in enumerate(head)}
rows_ideal = [[float(v) for v in l.split(",")] for l in lines[1:]]


def with_hardware(rows, path, shunt=0.0):
    """Ideal scans as this board reads them (with a shunt standing for
    `shunt` across every gage)."""
    with open(path, "w") as f:
        f.write(lines[0] + "\n")
        for r in rows:
            h = list(r)
            for c in astrains:
                h[col[c]] = again[c] * (r[col[c]] + shunt) + aoffset[c]
            for j, e in enc.items():
                h[col[j]] = r[col[j]] + e
            f.write(",".join([str(int(h[0]))] + [repr(v) for v in h[1:]]) + "\n")


with_hardware(rows_ideal, w("any_hw.csv"))
arr = np.array(rows_ideal)
# Its zero: no such arm stands straight up out of gravity (it swings in
# the horizontal plane), so its links are supported, unloaded: the sim
# with no gravity and no payload; then the same with a shunt across every
# gage, which the board reads through its gains.
g = w("any_zero_sim.yaml")
open(g, "w").write(f"robot: {planar}\nnodes:\n"
                   f"  acquire: {{plugin: sim_arm, rate_hz: {ARATE}, gravity: [0, 0, 0], noise: 1.0e-7, seed: 9}}\n"
                   f"  csv: {{plugin: csv, input: acquire, format: scan, path: {w('any_zero_ideal.csv')}}}\n")
run([exe, "run", g, "--quiet", "--scans", "2000"])
zero_rows = [[float(v) for v in l.split(",")] for l in open(w("any_zero_ideal.csv")).read().splitlines()[1:]]
with_hardware(zero_rows, w("any_zero.csv"))
with_hardware(zero_rows, w("any_shunt.csv"), shunt=-1.744e-3)


def amean(k, c):
    t = arr[:, col["t"]]
    sel = (t >= k * APOSE_T + 0.01) & (t <= (k + 1) * APOSE_T - 0.01)
    return float(np.mean(arr[sel, col[c]]))


ar = random.Random(3)
with open(w("any_refs.csv"), "w") as f:
    f.write(",".join(["pose", "t_start", "t_end", "x", "y", "z", "sigma_m"] + astrains + ["sigma_strain"]) + "\n")
    for k in range(12):
        cells = [f"p{k}", repr(k * APOSE_T + 0.01), repr((k + 1) * APOSE_T - 0.01)]
        cells += [repr(amean(k, "true_" + c) + ar.gauss(0, 5e-5)) for c in "xyz"] + ["5e-05"]
        cells += [repr(amean(k, c) + ar.gauss(0, 1e-7)) for c in astrains] + ["1e-07"]
        f.write(",".join(cells) + "\n")
c = run([exe, "calibrate", "--robot", planar, "--recording", w("any_hw.csv"), "--references", w("any_refs.csv"),
         "--zero", w("any_zero.csv"), "--shunt", w("any_shunt.csv"), "--shunt-strain", "-1.744e-3",
         "--fit", "gains,offsets,encoders", "--out", w("any_cal.yaml")])
text = open(w("any_cal.yaml")).read()
near = re.search(r"^  \d+ gains \([^)]*\): (.*)$", c.stdout, re.M)
held_gains = set(near[1].split(", ")) if near else set()
fitted = {m[0]: float(m[1]) for m in re.findall(r"^  ((?:upper|fore)_\w+): \{gain: ([-+.\deE]+)", text, re.M)}
signal = [s for s in astrains if max(abs(amean(k, s)) for k in range(NPOSES)) > 1e-5]
if not signal or any(s in held_gains for s in signal):
    fail(f"any arm: gages with signal held: {sorted(held_gains & set(signal))}\n{c.stdout}")
worst = max(abs(fitted[s] * again[s] - 1) for s in signal)
if worst > 0.005:
    fail(f"any arm: a fitted gain {worst:.3%} off the reciprocal of the gage's")
for j, e in enc.items():
    m = re.search(rf"^  {j}: \{{offset: ([-+.\deE]+), se: ([-+.\deE]+)", text, re.M)
    if not m or abs(float(m[1]) + e) > 3 * float(m[2]) + 2e-5:
        fail(f"any arm: encoder {j} read {e} rad off; fitted {m[1] if m else None} +- {m[2] if m else None}\n{text}")


if "  shunt: {file: " not in text:
    fail("any arm: the calibration does not name its shunt recording")
# The zero gave every offset: each within 3 standard errors of the board's.
for ch in astrains:
    m = re.search(rf"^  {ch}: \{{gain: [-+.\deE]+, gain_se: [-+.\deE]+, offset: ([-+.\deE]+), offset_se: ([-+.\deE]+)",
                  text, re.M)
    if not m or not abs(float(m[1]) - aoffset[ch]) < 3 * float(m[2]) or not float(m[2]) < 2e-7:
        fail(f"any arm, --zero: {ch} offset {m[1] if m else None} +- {m[2] if m else None}, the board's {aoffset[ch]}")


def any_means(data, k, cols):
    t = data["t"]
    sel = (t >= k * APOSE_T + 0.01) & (t <= (k + 1) * APOSE_T - 0.01)
    return {c: float(np.mean(data[c][sel])) for c in cols}


def any_errors(name, calibration=None):
    return rig.pipeline_errors(name, range(12, NPOSES), calibration, planar, w("any_hw.csv"), any_means)[0]


abefore, aafter = any_errors("any_uncal"), any_errors("any_cal", w("any_cal.yaml"))
if min(abefore) < 0.01 or max(aafter) > 0.003:
    fail(f"any arm: held-out errors uncalibrated {abefore}, calibrated {aafter} (of the deflection)")
print(f"any arm: {len(signal)} gages with signal, worst gain {worst:.3%} off; offsets from its zero, gains from its shunt; encoders found; held-out EECP error "
      f"uncalibrated {min(abefore):.2%}..{max(abefore):.2%}, calibrated {max(aafter):.3%} worst")
