#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""MCAP files as ROS 2 bags, read by Foxglove's own libraries (mcap_check.mjs:
@mcap/core, @foxglove/rosmsg, @foxglove/rosmsg2-serialization, yaml), never
by strainflow's reader.

    bag_test.py STRAINFLOW CONFIGS WORKDIR NODE CHECK_SCRIPT

For the paper's arm and for the planar arm of a URDF, one run writes an
.mcap (the mcap sink, every scan's topics) and a .sfrec; then convert
writes the .sfrec as an .mcap:
- profile ros2, every channel CDR with its QoS, the rosbag2 metadata
  listing every topic with its type and count (mcap_check.mjs);
- every message of every topic decodes by its ros2msg schema;
- ee_pose equals the recording's EECP (position to the bit, orientation the
  quaternion of the rotation vector, worked out here), joint_states its
  joint channels under the URDF's joint names, ee_deflection its deflection;
- the tf tree, composed here from the pose's frame, lands on the EECP;
  each marker's last point is its link's tip in tf;
- log_time and stamps on the Unix epoch, within this run's wall time;
- convert's topics are the sink's, message for message, from the .sfrec
  and from the sink's .mcap;
- convert refuses (exit 2) a URDF arm's recording without --robot, a
  --robot that is not the recording's, and a bad --state-rate.
"""
import json
import os
import re
import shutil
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "tests", "support"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mcap_support import fail, independent, run  # noqa: E402
from quaternions import qrot, quat_of  # noqa: E402

exe, configs, work, node, check_script = sys.argv[1:6]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)


def w(name):
    return os.path.join(work, name)


def check(path, *flags):
    return independent(node, check_script, path, *flags)


def topics_of(path):
    check(path, "--dump-topics", path + ".json")
    return json.load(open(path + ".json"))


def scan_csv(path):
    lines = open(path).read().splitlines()
    head = lines[0].split(",")
    return [dict(zip(head, (float(v) for v in line.split(",")))) for line in lines[1:]]


def compose(transforms, start, end):
    """The position of `end` in `start`, along the tree's edges."""
    parent = {t["child_frame_id"]: t for t in transforms}
    chain = []
    f = end
    while f != start:
        if f not in parent:
            fail(f"tf: no path from '{start}' to '{end}' (stuck at '{f}')")
        chain.append(parent[f]["transform"])
        f = parent[f]["header"]["frame_id"]
    p = (0.0, 0.0, 0.0)
    for t in chain:  # from the end up: p in the parent = R p + t
        q = t["rotation"]
        p = qrot((q["x"], q["y"], q["z"], q["w"]), p)
        p = tuple(p[k] + t["translation"][c] for k, c in enumerate("xyz"))
    return p


def check_arm(name, topics, rows, ns, frame, joints, tips, t0, t1):
    pose, defl, js = topics[f"/{ns}/ee_pose"], topics[f"/{ns}/ee_deflection"], topics[f"/{ns}/joint_states"]
    tf, markers = topics["/tf"], topics[f"/{ns}/arm_markers"]
    if not (len(pose) == len(defl) == len(js) == len(tf) == len(markers) == len(rows)):
        fail(f"{name}: {len(pose)} poses, {len(tf)} tf, {len(markers)} markers for {len(rows)} scans")
    worst_tf = worst_q = 0.0
    for k, row in enumerate(rows):
        m = pose[k]["message"]
        st = m["header"]["stamp"]
        stamp = st["sec"] * 10**9 + st["nanosec"]
        if not (t0 <= stamp <= t1) or abs(pose[k]["log_time"] - stamp) > 1e3:  # JSON's double: within 1 us
            fail(f"{name}: scan {k} stamped {stamp}, log_time {pose[k]['log_time']}: not this run's wall time")
        if m["header"]["frame_id"] != frame:
            fail(f"{name}: ee_pose in '{m['header']['frame_id']}', expected '{frame}'")
        p = m["pose"]["position"]
        if [p["x"], p["y"], p["z"]] != [row["x"], row["y"], row["z"]]:
            fail(f"{name}: scan {k}: ee_pose {p}, the recording's EECP {row['x'], row['y'], row['z']}")
        d = defl[k]["message"]["vector"]
        if [d["x"], d["y"], d["z"]] != [row["dx"], row["dy"], row["dz"]]:
            fail(f"{name}: scan {k}: ee_deflection {d}")
        want = quat_of(row["rx"], row["ry"], row["rz"])
        o = m["pose"]["orientation"]
        worst_q = max(worst_q, max(abs(o[c] - want[i]) for i, c in enumerate("xyzw")))
        j = js[k]["message"]
        if j["name"] != [n for n, _ in joints] or j["position"] != [row[c] for _, c in joints]:
            fail(f"{name}: scan {k}: joint_states {j['name']} {j['position']}")
        trs = tf[k]["message"]["transforms"]
        e = compose(trs, frame, "eecp")
        worst_tf = max(worst_tf, max(abs(e[i] - row[c]) for i, c in enumerate("xyz")))
        by_child = {t["child_frame_id"]: t for t in trs}
        for mk, (link, prefix) in zip(markers[k]["message"]["markers"], tips):
            tip = by_child[link + "_tip"]
            last = mk["points"][-1]
            if mk["header"]["frame_id"] != link or tip["header"]["frame_id"] != link or \
                    max(abs(last[c] - tip["transform"]["translation"][c]) for c in "xyz") > 1e-15:
                fail(f"{name}: scan {k}: marker of {link} ends at {last}, its tip in tf is {tip['transform']}")
            if tip["transform"]["translation"]["y"] != row[prefix + "_v"]:
                fail(f"{name}: scan {k}: {link}_tip's y is not {prefix}_v")
    if worst_q > 1e-15 or worst_tf > 1e-12:
        fail(f"{name}: orientation off by {worst_q}, tf composes {worst_tf} m from the EECP")
    print(f"{name}: {len(rows)} scans: ee_pose, ee_deflection and joint_states are the recording's; orientation the "
          f"rotation vector's quaternion to {worst_q:.1e}; tf composes to the EECP to {worst_tf:.1e} m; markers end at "
          "the tf tips")


def same_topics(name, a, b):
    """b's topics as a's, message for message, stamps aside (the mcap sink and
    the record sink each measure the clock's offset at their own start)."""
    if set(a) - set(b) != {"/diagnostics"} or set(b) - set(a):
        fail(f"{name}: convert wrote topics {sorted(b)}, the sink {sorted(a)}")

    def unstamped(v):
        if isinstance(v, dict):
            return {k: unstamped(x) for k, x in v.items() if k != "stamp"}
        if isinstance(v, list):
            return [unstamped(x) for x in v]
        return v
    for t in b:
        if [unstamped(m["message"]) for m in a[t]] != [unstamped(m["message"]) for m in b[t]]:
            fail(f"{name}: convert's {t} differs from the sink's")
        skew = max(abs(a[t][k]["log_time"] - b[t][k]["log_time"]) for k in range(len(b[t])))
        if skew > 50e6:
            fail(f"{name}: convert's {t} log times are up to {skew} ns from the sink's")
    print(f"{name}: convert's topics from the .sfrec equal the sink's message for message ({', '.join(sorted(b))})")


def one_arm(name, robot, acquire, est, ns, frame, joints, tips):
    g = w(name + ".yaml")
    with open(g, "w") as f:
        f.write(f"robot: {robot}\nnodes:\n  acquire: {acquire}\n{est}"
                f"  bag: {{plugin: mcap, input: last, path: {w(name + '.mcap')}, state_rate_hz: 0, namespace: {ns}}}\n"
                f"  rec: {{plugin: record, input: last, path: {w(name + '.sfrec')}}}\n")
    t0 = time.time_ns()
    run([exe, "run", g, "--scans", "1500", "--quiet"])
    t1 = time.time_ns()
    check(w(name + ".mcap"), "--expect-scans", "1500")
    run([exe, "convert", w(name + ".sfrec"), w(name + ".csv")])
    rows = scan_csv(w(name + ".csv"))
    sink = topics_of(w(name + ".mcap"))
    check_arm(name + " (mcap sink)", sink, rows, ns, frame, joints, tips, t0, t1)
    return t0, t1, sink, rows


configs = os.path.abspath(configs)
paper = os.path.join(configs, "robots", "unlv_three_link.yaml")
planar = os.path.join(configs, "robots", "planar_two_link.yaml")

# The paper's arm (in its older form, through the adapter): its links' frames
# G, P, l2, l2_tip, l3, l3_tip, end_effector, then eecp; a global node at the
# world's origin (a copy) before the sinks.
est = ("  f: {plugin: condition, input: acquire}\n  s: {plugin: lagrange, input: f}\n"
       "  c: {plugin: chain, input: s, variant: exact}\n  last: {plugin: global, input: c}\n")
t0, t1, sink, rows = one_arm("paper", paper, "{plugin: sim, rate_hz: 5000, motion: sine, shoulder: 0.3, elbow: -0.6, "
                             "payload: 5, noise: 1e-6}", est, "strainflow", "G",
                             [("yaw", "yaw"), ("shoulder", "shoulder"), ("elbow", "elbow")],
                             [("l2", "l2"), ("l3", "l3")])
run([exe, "convert", w("paper.sfrec"), w("paper_c.mcap"), "--state-rate", "0"])
conv = topics_of(w("paper_c.mcap"))
check_arm("paper (convert)", conv, rows, "strainflow", "G",
          [("yaw", "yaw"), ("shoulder", "shoulder"), ("elbow", "elbow")], [("l2", "l2"), ("l3", "l3")], t0, t1)
same_topics("paper", sink, conv)
# .mcap -> .mcap keeps the clock: the stamps stay this run's.
run([exe, "convert", w("paper.mcap"), w("paper_m.mcap"), "--state-rate", "0"])
check_arm("paper (.mcap -> .mcap)", topics_of(w("paper_m.mcap")), rows, "strainflow", "G",
          [("yaw", "yaw"), ("shoulder", "shoulder"), ("elbow", "elbow")], [("l2", "l2"), ("l3", "l3")], t0, t1)
# The default rate: at most 100 scans/s, evenly. The sim stamps a scan when
# it is taken, so the recording spans 0.2998 s plus however late its last
# read was (a loaded machine: past 0.3 s): one message per 10 ms of the span
# and one at its start, at most; a gap of more than 10 ms between two scans
# restarts the period there (it may cost one).
run([exe, "convert", w("paper.sfrec"), w("paper_100.mcap")])
n100 = len(topics_of(w("paper_100.mcap"))["/tf"])
stamps = [m["message"]["header"]["stamp"]["sec"] * 10**9 + m["message"]["header"]["stamp"]["nanosec"]
          for m in sink["/strainflow/ee_pose"]]
span = stamps[-1] - stamps[0]
most = span // 10**7 + 1
gaps = sum(1 for a, b in zip(stamps, stamps[1:]) if b - a > 10**7)
if not (most - 1 - gaps <= n100 <= most):
    fail(f"convert --state-rate 100 (default) of 1500 scans spanning {span} ns ({gaps} gaps over 10 ms): "
         f"{n100} tf messages, expected {most - 1 - gaps} to {most}")
print(check(w("paper_c.mcap"), "--bag-info"))

# The planar arm of a URDF: its base link's frame, its joints' names.
est = "  s: {plugin: lagrange, input: acquire}\n  last: {plugin: chain, input: s, variant: exact}\n"
t0, t1, sink, rows = one_arm("planar", planar, "{plugin: sim_arm, rate_hz: 1000, motion: sine, amplitude: 0.6, "
                             "frequency: 0.25, payload: 2}", est, "bench/arm", "bench",
                             [("shoulder", "shoulder"), ("elbow", "elbow")], [("upper", "upper"), ("fore", "fore")])

# convert refuses what it cannot honour, before writing anything (exit 2).
for args, want in [([w("planar.sfrec"), w("x.mcap")], "--robot"),
                   ([w("planar.sfrec"), w("x.mcap"), "--robot", paper], "is not the robot"),
                   ([w("paper.sfrec"), w("x.mcap"), "--state-rate", "fast"], "--state-rate"),
                   ([w("paper.sfrec"), w("x.mcap"), "--state-rate", "-1"], "--state-rate"),
                   ([w("paper.sfrec"), w("x.mcap"), "--robot", w("paper.sfrec")], "--robot")]:
    p = run([exe, "convert", *args], ok=(2,))
    if want not in p.stderr or os.path.exists(w("x.mcap")):
        fail(f"convert {' '.join(args)}: {p.stderr.strip()} (expected it to name {want}, and no file)")
run([exe, "convert", w("planar.sfrec"), w("planar_c.mcap"), "--robot", planar, "--state-rate", "0"])
conv = topics_of(w("planar_c.mcap"))
check_arm("planar (convert --robot)", conv, rows, "strainflow", "bench",
          [("shoulder", "shoulder"), ("elbow", "elbow")], [("upper", "upper"), ("fore", "fore")], t0, t1)
run([exe, "convert", w("planar.sfrec"), w("planar_s.mcap"), "--scans-only"])
if sorted(topics_of(w("planar_s.mcap"))) != []:
    fail("convert --scans-only wrote other topics than the scans")
print("convert refuses a URDF arm's recording without --robot, another robot, a bad --state-rate (exit 2, no file)")

# The planar arm without its tool link: the EECP on the flexible forearm, 5
# cm past its tip, so tf reaches it through fore_tip.
tip_arm = w("tip_arm")
os.makedirs(tip_arm)
urdf = open(os.path.join(configs, "robots", "planar_two_link.urdf")).read()
cut = re.sub(r'\s*<link name="tool"/>', "", re.sub(r'\s*<joint name="tool_mount".*?</joint>', "", urdf, flags=re.S))
if cut == urdf or "tool" in cut.split("<robot", 1)[1]:
    fail("tip_arm: the planar URDF's tool link and mount were not where this test cuts them")
open(os.path.join(tip_arm, "planar_two_link.urdf"), "w").write(cut)
open(os.path.join(tip_arm, "arm.yaml"), "w").write(
    open(planar).read().replace("eecp: {link: tool, offset: [0.05, 0.0, 0.0]}", "eecp: {link: fore, offset: [0.50, 0.0, 0.0]}"))
one_arm("tip_eecp", os.path.join(tip_arm, "arm.yaml"), "{plugin: sim_arm, rate_hz: 1000, motion: sine, amplitude: 0.6, "
        "frequency: 0.25, payload: 2}", est, "bench/arm", "bench",
        [("shoulder", "shoulder"), ("elbow", "elbow")], [("upper", "upper"), ("fore", "fore")])

# An arm whose URDF link is no tf frame id ('tool-1'): the ros2 sink refuses
# it at the node; the mcap sink records the scans and says why it writes no
# arm topics.
bad = w("bad")
os.makedirs(bad)
urdf = open(os.path.join(configs, "robots", "planar_two_link.urdf")).read().replace('"tool"', '"tool-1"')
open(os.path.join(bad, "planar_two_link.urdf"), "w").write(urdf)
side = open(planar).read().replace("link: tool,", "link: tool-1,")
open(os.path.join(bad, "arm.yaml"), "w").write(side)
g = w("bad.yaml")
acq = "{plugin: sim_arm, rate_hz: 1000, motion: sine, amplitude: 0.6, frequency: 0.25, payload: 2}"
open(g, "w").write(f"robot: {bad}/arm.yaml\nnodes:\n  acquire: {acq}\n{est}"
                   f"  bag: {{plugin: mcap, input: last, path: {w('bad.mcap')}}}\n")
p = run([exe, "run", g, "--scans", "300", "--quiet"])
if "tool-1" not in p.stderr or "no ee_pose, tf or markers" not in p.stderr:
    fail(f"mcap sink on an arm with a link 'tool-1': {p.stderr.strip()}")
if sorted(topics_of(w("bad.mcap"))) != ["/diagnostics"]:
    fail("mcap sink on an arm whose links make no tf tree: other topics than the scans and diagnostics")
check(w("bad.mcap"), "--expect-scans", "300")
open(g, "w").write(f"robot: {bad}/arm.yaml\nnodes:\n  acquire: {acq}\n{est}  pub: {{plugin: ros2, input: last}}\n")
p = run([exe, "validate", g], ok=(2,))
if "tool-1" not in p.stderr:
    fail(f"ros2 sink on an arm with a link 'tool-1': {p.stderr.strip()}")
print("a link that is no tf frame id: the ros2 sink refuses the node, the mcap sink records the scans and says why")
for ns in ["1arm", "arm/", "a b"]:
    open(g, "w").write(f"robot: {planar}\nnodes:\n  acquire: {acq}\n"
                       f"  bag: {{plugin: mcap, input: acquire, path: {w('ns.mcap')}, namespace: '{ns}'}}\n")
    p = run([exe, "validate", g], ok=(2,))
    if "namespace" not in p.stderr:
        fail(f"mcap sink namespace '{ns}': {p.stderr.strip()}")
print("the mcap sink refuses a namespace ROS 2 would not take (exit 2, naming the key)")

# An MCAP file whose strainflow header gives a clock offset that is no
# number (written here record by record: the magic, a Header, the
# Metadata record; cut there): refused naming it, no output.
import struct  # noqa: E402


def s(v):
    return struct.pack("<I", len(v)) + v


def record(op, body):
    return bytes([op]) + struct.pack("<Q", len(body)) + body


pairs = b"".join(s(k) + s(v) for k, v in [(b"format", b"1"), (b"channels", b"a"), (b"units", b""),
                                             (b"calibration", b""), (b"mono_to_epoch_ns", b"12x")])
blob = (b"\x89MCAP0\r\n" + record(0x01, s(b"ros2") + s(b"test")) +
        record(0x0C, s(b"strainflow") + struct.pack("<I", len(pairs)) + pairs))
open(w("badclock.mcap"), "wb").write(blob)
p = run([exe, "convert", w("badclock.mcap"), w("badclock.csv")], ok=(1,))
if "mono_to_epoch_ns '12x'" not in p.stderr or os.path.exists(w("badclock.csv")):
    fail(f"badclock.mcap: {p.stderr.strip()}")
print("an MCAP header whose clock offset is no number: refused naming it")
