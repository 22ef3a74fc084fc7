#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""strainflow and a second DDS implementation (eProsima Fast DDS, through
tests/fastdds/fastdds_peer.cpp) on one domain of this test's own, on
loopback.

1. ROS 2 out: the ros2 sink publishes; the Fast DDS peer subscribes to
   rt/<ns>/ee_pose (geometry_msgs/PoseStamped) and rt/tf (tf2_msgs/
   TFMessage). Every pose equals the estimate CSV of the same run: the
   position exactly, the quaternion to the one this script computes from
   the CSV's rotation vector (axis-angle, its own formula); the frame ids
   are the URDF's links and the robot file's `frames:` (world, eecp);
   composing the tf chain G -> ... -> eecp here gives the CSV's EECP to
   1e-12 m (the exact chain).
2. Raw scans in: the Fast DDS peer publishes a Scan CSV as strainflow
   ScanBlock samples; `dds_in` feeds the estimator; its estimate CSV is
   byte for byte that of `replay` on the same Scan CSV.

    ros2_interop_test.py STRAINFLOW FASTDDS_PEER CONFIGS_DIR WORKDIR DOMAIN
"""
import csv
import math
import re
import time
import os
import shutil
import subprocess
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from quaternions import qmul, qrot, quat_of  # noqa: E402

exe, peer, configs, work, domain = sys.argv[1:6]
domain = int(domain)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
env = dict(os.environ, CYCLONEDDS_URI=f"file://{configs}/cyclonedds-loopback.xml")
SCANS = 2000
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


def write(name, text):
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


# A robot file (the paper's arm in its older form) naming the world's and
# the EECP's frames; every other frame is a link's (G, the base link, ...).
with open(os.path.join(configs, "robots", "unlv_three_link.yaml")) as f:
    robot_text = f.read()
frames = {"world": "map", "eecp": "arm_eecp"}
robot = write("robot.yaml", robot_text + "frames: {" + ", ".join(f"{k}: {v}" for k, v in frames.items()) + "}\n")
frames.update({"global": "G", "base": "P", "link2": "l2", "link2_tip": "l2_tip", "link3": "l3", "link3_tip": "l3_tip",
               "end_effector": "end_effector"})
stages = """  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape, variant: exact}
  transform: {plugin: global, input: rbme}
"""

# --- 1. ROS 2 out, Fast DDS in -------------------------------------------
graph = write("ros2_out.yaml", f"""robot: {robot}
block_size: 50
nodes:
  acquire:   {{plugin: sim, rate_hz: 2000, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5}}
{stages}  csv:       {{plugin: csv, input: transform, path: {work}/est.csv}}
  ros:       {{plugin: ros2, input: transform, domain: {domain}, namespace: arm1, tf_rate_hz: 0,
               depth: 100000, wait_readers: 1, wait_ms: 20000, diagnostics_hz: 20}}
""")
sub = subprocess.Popen([peer, "sub", str(domain), "arm1", str(SCANS), "60", f"{work}/pose.csv", f"{work}/tf.csv",
                        f"{work}/markers.csv", f"{work}/diag.csv"],
                       env=env, stdout=subprocess.PIPE, text=True)
check(sub.stdout.readline().strip() == "fastdds_peer: subscribed", "the Fast DDS subscriber started")
run = subprocess.run([exe, "run", graph, "--scans", str(SCANS), "--quiet"], env=env, capture_output=True, text=True)
check(run.returncode == 0, f"strainflow run (ros2 sink) exited {run.returncode}: {run.stderr[-2000:]}")
out, _ = sub.communicate(timeout=90)
print(out.strip())
check(sub.returncode == 0, f"the Fast DDS subscriber exited {sub.returncode}")

est = rows(f"{work}/est.csv")
poses = rows(f"{work}/pose.csv") if os.path.exists(f"{work}/pose.csv") else []
check(len(est) == SCANS, f"{len(est)} estimate rows, expected {SCANS}")
check(len(poses) == SCANS, f"{len(poses)} poses received, expected {SCANS}")


worst_q = 0.0
for k, (e, p) in enumerate(zip(est, poses)):
    if k == 0 or k == len(poses) - 1:
        pass
    same = all(float(p[c]) == float(e[c]) for c in "xyz")
    if not same:
        check(False, f"pose {k}: position {p['x']},{p['y']},{p['z']} != estimate {e['x']},{e['y']},{e['z']}")
        break
    q = quat_of(float(e["rx"]), float(e["ry"]), float(e["rz"]))
    got = [float(p[c]) for c in ("qx", "qy", "qz", "qw")]
    worst_q = max(worst_q, max(abs(a - b) for a, b in zip(q, got)))
    if p["frame_id"] != frames["global"]:
        check(False, f"pose {k}: frame_id {p['frame_id']!r}, the base link is {frames['global']!r}")
        break
check(worst_q < 1e-12, f"quaternions differ from axis-angle of the rotation vector by {worst_q:.3g}")
stamps = [int(p["sec"]) * 10**9 + int(p["nanosec"]) for p in poses]
check(all(b >= a for a, b in zip(stamps, stamps[1:])), "pose stamps in acquisition order")
check(all(abs(s * 1e-9 - time.time()) < 600 for s in stamps[:1]), "stamps on the Unix epoch")
print(f"poses: {len(poses)} equal to the estimate CSV; quaternion max difference {worst_q:.2e}")

# tf: group by stamp, compose G -> eecp, compare with the CSV row of the same
# stamp (scans read in one burst may share a stamp: the last of each counts).
def compose(tfs, names, where):
    """The last frame's origin in the first's, through the tf edges of one
    stamp (child -> its row) along `names`; NaN where an edge is missing."""
    pos, rot = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
    for parent, child in zip(names, names[1:]):
        t = tfs.get(child)
        if t is None or t["parent"] != parent:
            check(False, f"{where}: no {parent} -> {child}")
            return (math.nan,) * 3
        off = qrot(rot, (float(t["x"]), float(t["y"]), float(t["z"])))
        pos = tuple(a + b for a, b in zip(pos, off))
        rot = qmul(rot, [float(t[c]) for c in ("qx", "qy", "qz", "qw")])
    return pos


tf_rows = rows(f"{work}/tf.csv") if os.path.exists(f"{work}/tf.csv") else []
chain = ["global", "base", "link2", "link2_tip", "link3", "link3_tip", "end_effector", "eecp"]
by_stamp = {}
for r in tf_rows:
    by_stamp.setdefault(int(r["sec"]) * 10**9 + int(r["nanosec"]), {})[r["child"]] = r
est_by_stamp = dict(zip(stamps, est))
matched, worst_p = 0, 0.0
for s, tfs in by_stamp.items():
    if s not in est_by_stamp:
        continue
    e = est_by_stamp[s]
    w = tfs.get(frames["global"])
    if w is None or w["parent"] != frames["world"]:
        check(False, "the tf message has no world -> G transform")
        break
    # world z up, G y up: G's +y is world's +z.
    up = qrot([float(w[c]) for c in ("qx", "qy", "qz", "qw")], (0.0, 1.0, 0.0))
    check(max(abs(a - b) for a, b in zip(up, (0, 0, 1))) < 1e-12, "world -> G turns G's y up to world's z")
    pos = compose(tfs, [frames[c] for c in chain], f"tf at {s}")
    worst_p = max(worst_p, max(abs(pos[i] - float(e[c])) for i, c in enumerate("xyz")))
    matched += 1
# A scan's stamp is when the driver took it, so a stalled host (a loaded CI
# machine) hands over bursts that share one: every distinct stamp of the
# poses must have its tf message, and tf must have no stamp of its own.
check(set(by_stamp) == set(est_by_stamp) and matched == len(est_by_stamp) > 0,
      f"{matched} tf stamps matched an estimate row, of {len(est_by_stamp)} distinct pose stamps "
      f"({len(set(by_stamp) - set(est_by_stamp))} tf stamps no pose has)")
check(worst_p < 1e-12, f"the tf chain's eecp differs from the estimate's EECP by {worst_p:.3g} m")
print(f"tf: {matched} distinct stamps, G -> eecp composed equals the EECP to {worst_p:.2e} m")

# Markers: a line strip per link in its root frame, ending at its deflected
# tip: the tf translation link2 -> link2_tip (link3 -> link3_tip) of the same stamp.
markers = rows(f"{work}/markers.csv") if os.path.exists(f"{work}/markers.csv") else []
check(len(markers) >= 2 * matched, f"{len(markers)} markers, expected two per tf message")
worst_m, seen = 0.0, 0
unique = {s for s in stamps if stamps.count(s) == 1} if len(stamps) < 5000 else set(stamps)
for m in markers:
    s = int(m["sec"]) * 10**9 + int(m["nanosec"])
    tip_frame = {frames["link2"]: frames["link2_tip"], frames["link3"]: frames["link3_tip"]}.get(m["frame_id"])
    check(tip_frame is not None and m["type"] == "4" and m["points"] == "17",
          f"a marker in frame {m['frame_id']!r}, type {m['type']}, {m['points']} points")
    if tip_frame is None or s not in unique or s not in by_stamp or tip_frame not in by_stamp[s]:
        continue
    t = by_stamp[s][tip_frame]
    worst_m = max(worst_m, max(abs(float(m[c + "_last"]) - float(t[c])) for c in "xyz"))
    seen += 1
check(seen > 0 and worst_m < 1e-12, f"marker tips differ from the tf tips by {worst_m:.3g} m ({seen} compared)")
print(f"markers: {len(markers)}, tips equal to tf's to {worst_m:.2e} m")

# Diagnostics: one status per node, named strainflow/<node>, with the summary's counters.
diag = rows(f"{work}/diag.csv") if os.path.exists(f"{work}/diag.csv") else []
names = {d["name"] for d in diag}
want = {f"strainflow/{n}" for n in ("acquire", "filter", "shape", "rbme", "transform", "csv", "ros")}
check(want <= names, f"diagnostics name {sorted(names)}, expected {sorted(want)}")
last_acq = [d for d in diag if d["name"] == "strainflow/acquire"]
kv = dict(x.split("=", 1) for x in last_acq[-1]["values"].split(";") if x) if last_acq else {}
check(kv.get("scans_out") == str(SCANS) and last_acq[-1]["hardware_id"] == "arm1" and last_acq[-1]["level"] == "0",
      f"the last diagnostics of acquire: {last_acq[-1] if last_acq else None}")
print(f"diagnostics: {len(diag)} statuses of {len(names)} nodes; acquire's last scans_out {kv.get('scans_out')}")

# --- 1b. Any other arm: the planar two-link arm's own tf tree -----------------
# Its URDF (robots/planar_two_link.urdf): bench -> shoulder (0, 0, 0.10),
# about z -> upper (0.60 m, flexible, rigid elbow) -> elbow about z -> fore
# (0.45 m, flexible) -> tool_mount (fixed) -> tool; the EECP 0.05 m along
# the tool's x. Composed here from the tf the Fast DDS peer received, base
# to EECP, it must land on the chain's EECP; its first edges are checked
# against those numbers by hand.
planar = os.path.join(configs, "robots", "planar_two_link.yaml")
graph_any = write("ros2_any.yaml", f"""robot: {planar}
block_size: 50
nodes:
  acquire: {{plugin: sim_arm, rate_hz: 2000, motion: sine, amplitude: 0.6, frequency: 0.5, payload: 2}}
  shape:   {{plugin: lagrange, input: acquire}}
  rbme:    {{plugin: chain, input: shape, variant: exact}}
  csv:     {{plugin: csv, input: rbme, path: {work}/any_est.csv, extra: [shoulder, elbow]}}
  ros:     {{plugin: ros2, input: rbme, domain: {domain}, namespace: arm2, tf_rate_hz: 0, depth: 100000,
             wait_readers: 1, wait_ms: 20000, diagnostics_hz: 0}}
""")
ANY = 1000
sub = subprocess.Popen([peer, "sub", str(domain), "arm2", str(ANY), "60", f"{work}/any_pose.csv", f"{work}/any_tf.csv",
                        f"{work}/any_markers.csv", f"{work}/any_diag.csv"], env=env, stdout=subprocess.PIPE, text=True)
check(sub.stdout.readline().strip() == "fastdds_peer: subscribed", "the Fast DDS subscriber started (any arm)")
run = subprocess.run([exe, "run", graph_any, "--scans", str(ANY), "--quiet"], env=env, capture_output=True, text=True)
check(run.returncode == 0, f"strainflow run (ros2 sink, any arm) exited {run.returncode}: {run.stderr[-2000:]}")
sub.communicate(timeout=90)
aest = rows(f"{work}/any_est.csv")
aposes = rows(f"{work}/any_pose.csv") if os.path.exists(f"{work}/any_pose.csv") else []
check(len(aposes) == ANY == len(aest), f"any arm: {len(aposes)} poses, {len(aest)} estimate rows, expected {ANY}")
check(all(p["frame_id"] == "bench" and all(float(p[c]) == float(e[c]) for c in "xyz") for p, e in zip(aposes, aest)),
      "any arm: a pose not in frame bench, or not the chain's EECP")
astamps = [int(p["sec"]) * 10**9 + int(p["nanosec"]) for p in aposes]
aby_stamp = {}
for r in (rows(f"{work}/any_tf.csv") if os.path.exists(f"{work}/any_tf.csv") else []):
    aby_stamp.setdefault(int(r["sec"]) * 10**9 + int(r["nanosec"]), {})[r["child"]] = r
achain = ["world", "bench", "upper", "upper_tip", "fore", "fore_tip", "tool", "eecp"]
matched, worst_p, worst_h = 0, 0.0, 0.0
for s, e in zip(astamps, aest):
    tfs = aby_stamp.get(s)
    if tfs is None or astamps.count(s) > 1:
        continue
    pos = compose(tfs, achain, f"any arm: tf at {s}")
    worst_p = max(worst_p, max(abs(pos[i] - float(e[c])) for i, c in enumerate("xyz")))
    # By hand: bench -> upper is (0, 0, 0.10) turned by the shoulder about z;
    # tool -> eecp is (0.05, 0, 0).
    q1 = float(e["shoulder"])
    up, ee = tfs["upper"], tfs["eecp"]
    want = {"x": 0, "y": 0, "z": 0.10, "qx": 0, "qy": 0, "qz": math.sin(q1 / 2), "qw": math.cos(q1 / 2)}
    worst_h = max(worst_h, max(abs(float(up[k]) - v) for k, v in want.items()),
                  abs(float(ee["x"]) - 0.05), abs(float(ee["y"])), abs(float(ee["z"])))
    matched += 1
check(matched > 100, f"any arm: {matched} tf stamps compared")
check(worst_p < 1e-12, f"any arm: the tf tree's eecp differs from the chain's EECP by {worst_p:.3g} m")
check(worst_h < 1e-12, f"any arm: bench -> upper or tool -> eecp differs from the URDF's numbers by {worst_h:.3g}")
amarkers = rows(f"{work}/any_markers.csv") if os.path.exists(f"{work}/any_markers.csv") else []
check(amarkers and {m["frame_id"] for m in amarkers} == {"upper", "fore"},
      f"any arm: markers in frames {sorted({m['frame_id'] for m in amarkers})}, expected upper and fore")
aunique = {s for s in astamps if astamps.count(s) == 1} & set(aby_stamp)  # scans of one stamp each
worst_m = max((max(abs(float(m[c + "_last"]) - float(aby_stamp[int(m["sec"]) * 10**9 + int(m["nanosec"])]
                                                  [m["frame_id"] + "_tip"][c])) for c in "xyz")
               for m in amarkers if int(m["sec"]) * 10**9 + int(m["nanosec"]) in aunique), default=1)
check(worst_m < 1e-12, f"any arm: marker tips differ from the tf tips by {worst_m:.3g} m")
print(f"any arm: {len(aposes)} poses in bench; tf {' -> '.join(achain)} composed equals the chain's EECP to "
      f"{worst_p:.2e} m ({matched} stamps), the URDF's numbers to {worst_h:.2e}; {len(amarkers)} markers")

# --- 2. Fast DDS raw scans in, dds_in -------------------------------------
# The sim's truth channels, in its order: each link's tip values, the EECP's.
extras = [f"true_{l}_{q}" for l in ("l2", "l3") for q in ("u", "v", "w", "tx", "ty", "tz")] + \
    ["true_x", "true_y", "true_z", "true_dx", "true_dy", "true_dz"]
scan_graph = write("scans.yaml", f"""robot: {robot}
nodes:
  acquire: {{plugin: sim, rate_hz: max, motion: sine, payload: 5, noise: 2e-6}}
  csv:     {{plugin: csv, input: acquire, format: scan, path: {work}/scans.csv}}
""")
r = subprocess.run([exe, "run", scan_graph, "--scans", str(SCANS), "--quiet"], env=env, capture_output=True, text=True)
check(r.returncode == 0, f"writing the Scan CSV: {r.stderr[-1000:]}")
ref = write("ref.yaml", f"""robot: {robot}
nodes:
  acquire:   {{plugin: replay, path: {work}/scans.csv}}
{stages}  csv:       {{plugin: csv, input: acquire_end, path: {work}/ref.csv}}
""".replace("input: acquire_end", "input: transform"))
r = subprocess.run([exe, "run", ref, "--quiet"], env=env, capture_output=True, text=True)
check(r.returncode == 0, f"replay of the Scan CSV: {r.stderr[-1000:]}")
dds = write("dds_in.yaml", f"""robot: {robot}
block_size: 100
nodes:
  acquire:   {{plugin: dds_in, domain: {domain}, robot_id: 7, profile: reliable, durability: transient_local, extra: [{', '.join(extras)}]}}
{stages}  csv:       {{plugin: csv, input: transform, path: {work}/dds.csv}}
""")
est_proc = subprocess.Popen([exe, "run", dds, "--scans", str(SCANS), "--quiet"], env=env, stderr=subprocess.PIPE,
                            text=True)
pub = subprocess.run([peer, "pub-scans", str(domain), "7", f"{work}/scans.csv", "100", "30"], env=env,
                     capture_output=True, text=True)
print(pub.stdout.strip(), pub.stderr.strip())
check(pub.returncode == 0, f"the Fast DDS publisher exited {pub.returncode}")
try:
    _, err = est_proc.communicate(timeout=60)
except subprocess.TimeoutExpired:
    est_proc.kill()
    _, err = est_proc.communicate()
check(est_proc.returncode == 0, f"dds_in's pipeline exited {est_proc.returncode}: {err[-1000:]}")
a = open(f"{work}/ref.csv").read() if os.path.exists(f"{work}/ref.csv") else ""
b = open(f"{work}/dds.csv").read() if os.path.exists(f"{work}/dds.csv") else "-"
check(a == b and a.count("\n") == SCANS + 1,
      f"dds_in's estimate ({b.count(chr(10))} lines) differs from replay's ({a.count(chr(10))} lines)")
print(f"raw scans from Fast DDS: estimate CSV {'identical to' if a == b else 'DIFFERENT from'} replay's")

# --- 3. Joint angles from a ROS 2 JointState topic (Fast DDS publishes) ---
# The peer's angles are linear in the stamp t (s, modulo 1e5): yaw = 0.05 +
# 0.01 t, shoulder = 0.30 + 0.02 t, elbow = -0.60 + 0.03 t.
jgraph = write("joints.yaml", f"""robot: {robot}
block_size: 20
nodes:
  acquire: {{plugin: sim, rate_hz: 500, motion: sine, payload: 5}}
  joints:  {{plugin: ros2_joints, input: acquire, domain: {domain}, topic: arm1/joint_states, max_age_ms: 100}}
""" + stages.replace("input: acquire", "input: joints") +
f"""  csv:     {{plugin: csv, input: transform, path: {work}/joints.csv, extra: [yaw, shoulder, elbow]}}
""")
jpub = subprocess.Popen([peer, "pub-joints", str(domain), "rt/arm1/joint_states", "1000", "4"], env=env,
                        stdout=subprocess.PIPE, text=True)
t_start = time.time()
r = subprocess.run([exe, "run", jgraph, "--duration", "2", "--quiet"], env=env, capture_output=True, text=True)
t_end = time.time()
jout, _ = jpub.communicate(timeout=30)
print(jout.strip())
check(r.returncode == 0, f"the ros2_joints run exited {r.returncode}: {r.stderr[-1000:]}")
jrows = rows(f"{work}/joints.csv") if os.path.exists(f"{work}/joints.csv") else []
check(len(jrows) > 500, f"{len(jrows)} scans through ros2_joints")
worst, offsets, flagged = 0.0, [], 0
for row in jrows:
    tj = (float(row["yaw"]) - 0.05) / 0.01
    worst = max(worst, abs(float(row["shoulder"]) - (0.30 + 0.02 * tj)), abs(float(row["elbow"]) - (-0.60 + 0.03 * tj)))
    offsets.append(tj - float(row["t"]))
    flagged += (int(row["flags"]) & 4 != 0)
check(worst < 1e-9, f"the three angles are not of one stamp: {worst:.3g} rad off the publisher's line")
lo_t, hi_t = (t_start - 1) % 1e5, (t_end + 1) % 1e5
tjs = [(float(x["yaw"]) - 0.05) / 0.01 for x in jrows]
check(jrows and lo_t <= min(tjs) and max(tjs) <= hi_t, f"the angles' stamps {min(tjs) if tjs else 0:.3f}.."
      f"{max(tjs) if tjs else 0:.3f} outside the run's wall time {lo_t:.3f}..{hi_t:.3f}")
spread = (max(offsets) - min(offsets)) if offsets else 1
check(spread < 0.05, f"joint time minus scan time spreads over {spread * 1e3:.1f} ms (matched by time: < 50 ms)")
check(flagged == 0, f"{flagged} scans flagged stale while the controller published at 1 kHz")
print(f"ros2_joints: {len(jrows)} scans, angles of one stamp to {worst:.1e} rad, time offset spread "
      f"{spread * 1e3:.2f} ms, {flagged} flagged")
# Garbage among the samples: refused, counted, and the good ones still used.
jpub = subprocess.Popen([peer, "pub-joints", str(domain), "rt/arm1/joint_states", "1000", "3", "garbage"], env=env,
                        stdout=subprocess.PIPE, text=True)
r = subprocess.run([exe, "run", jgraph, "--duration", "1.5", "--quiet"], env=env, capture_output=True, text=True)
jout, _ = jpub.communicate(timeout=30)
m = re.search(r"ros2_joints: (\d+) JointState samples on rt/arm1/joint_states refused", r.stderr)
grows = rows(f"{work}/joints.csv") if os.path.exists(f"{work}/joints.csv") else []
gworst = max((abs(float(x["shoulder"]) - (0.30 + 0.02 * (float(x["yaw"]) - 0.05) / 0.01)) for x in grows), default=1)
check(r.returncode == 0 and m and int(m.group(1)) > 100 and grows and gworst < 1e-9,
      f"garbage JointState: exit {r.returncode}, refused {m.group(1) if m else None}, {len(grows)} scans, "
      f"worst {gworst:.3g}; {r.stderr[-300:]}")
print(f"ros2_joints with garbage samples ({jout.strip()}): {m.group(1) if m else '?'} refused, the scans' angles "
      f"still of one stamp to {gworst:.1e} rad")
# No publisher: refused at start naming the topic; with wait_ms 0, every scan flagged.
r = subprocess.run([exe, "run", jgraph, "--duration", "1", "--quiet", "--set", "nodes.joints.topic=nobody_here",
                    "--set", "nodes.joints.wait_ms=300"], env=env, capture_output=True, text=True)
check(r.returncode == 1 and "rt/nobody_here" in r.stderr, f"no JointState: exit {r.returncode}, {r.stderr.strip()[-300:]}")
r = subprocess.run([exe, "run", jgraph, "--duration", "1", "--quiet", "--set", "nodes.joints.topic=nobody_here",
                    "--set", "nodes.joints.wait_ms=0"], env=env, capture_output=True, text=True)
stale = rows(f"{work}/joints.csv")
check(r.returncode == 0 and stale and all(int(x["flags"]) & 4 for x in stale),
      "without JointState every scan is flagged")
r = subprocess.run([exe, "validate", jgraph, "--set", "nodes.joints.names=[yaw, shoulder]"], env=env,
                   capture_output=True, text=True)
check(r.returncode == 2 and "names" in r.stderr, f"two joint names: exit {r.returncode}, {r.stderr.strip()[-300:]}")

# --- Refusals: a bad frame id in the robot file, a bad namespace ---------
bad_robot = write("bad_robot.yaml", robot_text + "frames: {link2: 'arm l2'}\n")
r = subprocess.run([exe, "validate", graph, "--set", f"robot={bad_robot}"], env=env, capture_output=True, text=True)
check(r.returncode == 2 and "frames.link2" in r.stderr, f"a frame id with a space: exit {r.returncode}, {r.stderr.strip()[-300:]}")
r = subprocess.run([exe, "validate", graph, "--set", "nodes.ros.namespace=1arm"], env=env, capture_output=True,
                   text=True)
check(r.returncode == 2 and "namespace" in r.stderr, f"namespace 1arm: exit {r.returncode}, {r.stderr.strip()[-300:]}")

# Any arm whose links cannot make a tf tree: a link named as another's tip frame.
with open(os.path.join(configs, "robots", "planar_two_link.urdf")) as f:
    write("clash.urdf", f.read().replace('"fore"', '"upper_tip"'))
with open(planar) as f:
    write("clash.yaml", f.read().replace("\n  fore:", "\n  upper_tip:").replace("planar_two_link.urdf", "clash.urdf"))
r = subprocess.run([exe, "validate", graph_any, "--set", f"robot={work}/clash.yaml"], env=env, capture_output=True,
                   text=True)
check(r.returncode == 2 and "nodes.ros" in r.stderr and "'upper_tip', a URDF link's name" in r.stderr,
      f"a link named as a tip frame: exit {r.returncode}, {r.stderr.strip()[-300:]}")

if failures:
    print(f"{len(failures)} failure(s)", file=sys.stderr)
    sys.exit(1)
print("ok")
