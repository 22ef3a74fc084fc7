#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""MCAP end to end, from outside: strainflow writes, Foxglove's @mcap/core
(mcap_check.mjs, node) reads independently; convert and replay read back.

    mcap_test.py STRAINFLOW ROBOT WORKDIR NODE CHECK_SCRIPT

- one sim run into a .sfrec (record) and two .mcap files (mcap sink, zstd
  and lz4): the independent reader finds every message through the index
  and the stream, the statistics and indexes agree with the data, the
  schemas parse; every scan from 0 to the last, no gaps;
- .sfrec -> Scan CSV equals .mcap -> Scan CSV and .sfrec -> .mcap -> Scan
  CSV byte for byte; replay of the .mcap gives the same Scan CSV;
- SIGKILL mid-run (after 2 s): the stream reader reads the file to its last chunk with
  no scan missing before it; convert rewrites it with a summary that the
  indexed reader accepts, the same scans;
- a cut anywhere is read to the last whole chunk and reported; a flipped
  byte inside a chunk is refused naming the damage (exit 1, never a crash);
- rotation by size gives several files, each whole, together every scan.
"""
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mcap_support import fail, independent, run  # noqa: E402

exe, robot, work, node, check_script = sys.argv[1:6]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)


def check(path, *flags):
    return json.loads(independent(node, check_script, path, *flags))


def graph(name, body):
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(f"robot: {robot}\nnodes:\n" + body)
    return path


def w(name):
    return os.path.join(work, name)


sim = "  acquire: {plugin: sim, rate_hz: 5000, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5, noise: 1e-6}\n"
est = ("  filter: {plugin: condition, input: acquire}\n  shape: {plugin: lagrange, input: filter}\n"
       "  rbme: {plugin: chain, input: shape}\n  transform: {plugin: global, input: rbme}\n")

# 1. One run, three files.
g = graph("rec.yaml", sim + est +
          f"  rec: {{plugin: record, input: acquire, path: {w('a.sfrec')}}}\n"
          f"  raw: {{plugin: mcap, input: acquire, path: {w('raw.mcap')}, chunk_kib: 256}}\n"
          f"  raw4: {{plugin: mcap, input: acquire, path: {w('raw4.mcap')}, compression: lz4}}\n"
          f"  est: {{plugin: mcap, input: transform, path: {w('est.mcap')}, compression: none, state_rate_hz: 0}}\n")
run([exe, "run", g, "--scans", "10000", "--quiet"])
for f in ["raw.mcap", "raw4.mcap", "est.mcap"]:
    s = check(w(f), "--expect-scans", "10000")
    if s["first"] != 0 or s["last"] != 9999 or s["gaps"]:
        fail(f"{f}: scans {s['first']}..{s['last']} with {s['gaps']} missing")
    if s["metadata"] != ["strainflow", "rosbag2"] or sorted(s["attachments"]) != ["graph.yaml", "robot.yaml"]:
        fail(f"{f}: metadata {s['metadata']}, attachments {s['attachments']}")
    if f == "raw.mcap" and s["chunks"] < 2:
        fail("raw.mcap: expected several chunks at chunk_kib 256")
est = check(w("est.mcap"))
if est["topics"].get("/strainflow/ee_pose") != 10000 or est["topics"].get("/tf") != 10000:
    fail(f"est.mcap: ee_pose and tf one message per scan with state_rate_hz 0: {est['topics']}")
print(f"independent reader: raw {check(w('raw.mcap'))['chunks']} chunks (zstd), lz4, uncompressed: every scan, "
      f"indexes and statistics agree; est.mcap topics {est['topics']}")

# 2. Byte for byte.
run([exe, "convert", w("a.sfrec"), w("a.csv")])
run([exe, "convert", w("raw.mcap"), w("raw.csv")])
run([exe, "convert", w("raw4.mcap"), w("raw4.csv")])
run([exe, "convert", w("a.sfrec"), w("b.mcap")])
run([exe, "convert", w("b.mcap"), w("b.csv")])
ref = open(w("a.csv"), "rb").read()
for f in ["raw.csv", "raw4.csv", "b.csv"]:
    if open(w(f), "rb").read() != ref:
        fail(f"{f} differs from .sfrec -> Scan CSV")
check(w("b.mcap"), "--expect-scans", "10000")
g = graph("replay.yaml", f"  src: {{plugin: replay, path: {w('b.mcap')}}}\n"
          f"  out: {{plugin: csv, input: src, format: scan, path: {w('replayed.csv')}}}\n")
run([exe, "run", g, "--quiet"])
if open(w("replayed.csv"), "rb").read() != ref:
    fail("replay of the .mcap differs from the recording's Scan CSV")
print("byte for byte: .sfrec -> CSV = .mcap -> CSV = .sfrec -> .mcap -> CSV = replay of the .mcap")

# The scans in CDR, as Foxglove's ROS 2 libraries decode them: every value
# the recording's (its Scan CSV, shortest round-trip text) to the bit.
s = check(w("raw.mcap"), "--dump-scans", w("raw_dump.json"))
if s["encodings"].get("/strainflow/scans") != "cdr":
    fail(f"raw.mcap: /strainflow/scans in {s['encodings'].get('/strainflow/scans')}, expected cdr")
dump = json.load(open(w("raw_dump.json")))
lines = open(w("a.csv")).read().splitlines()
head = lines[0].split(",")
if head[0] != "seq" or head[1:1 + len(dump["channels"])] != dump["channels"]:
    fail(f"the decoded channels {dump['channels'][:4]}... are not the recording's {head[:6]}...")
nc = len(dump["channels"])
for i, line in enumerate(lines[1:]):
    cells = line.split(",")
    want = [float(v) for v in cells[1:1 + nc]]
    if int(cells[0]) != dump["seq"][i] or dump["samples"][i * nc:(i + 1) * nc] != want:
        fail(f"scan {i}: Foxglove's CDR reader decoded seq {dump['seq'][i]}, other values than the recording's")
print(f"Foxglove's rosmsg2-serialization decodes /scans (cdr, ros2msg): {len(lines) - 1} scans x {nc} channels "
      "equal to the recording's")

# Files of the JSON layout (before CDR) still read: a 200-scan file written
# then, against the same scans through .sfrec.
legacy = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "json_layout.mcap")
sample = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "pipeline_configs", "data",
                      "sample_scans.csv")
check(legacy, "--expect-scans", "200")
run([exe, "convert", legacy, w("legacy.csv")])
run([exe, "convert", sample, w("sample.sfrec")])
run([exe, "convert", w("sample.sfrec"), w("sample.csv")])
if open(w("legacy.csv"), "rb").read() != open(w("sample.csv"), "rb").read():
    fail("the JSON-layout MCAP file does not read back to its scans")
print("a JSON-layout file (before CDR) reads back to its 200 scans byte for byte")

# 3. SIGKILL mid-run.
g = graph("kill.yaml", sim + f"  raw: {{plugin: mcap, input: acquire, path: {w('killed.mcap')}, chunk_s: 0.2}}\n")
p = subprocess.Popen([exe, "run", g, "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
time.sleep(2)
p.send_signal(signal.SIGKILL)
p.wait()
s = check(w("killed.mcap"), "--stream-only")
if s["complete"]:
    fail("a killed run's file has a footer?")
if s["first"] != 0 or s["gaps"] or s["scans"] < 3000:
    fail(f"killed.mcap: scans {s['first']}..{s['last']}, {s['gaps']} missing, {s['scans']} in all (expected >= 3000 from 0)")
c = run([exe, "convert", w("killed.mcap"), w("fixed.mcap")])
# The kill lands between records (no Data End) or, when a chunk's write was
# under way (slower builds: ASan), inside one; either way convert says so.
if "without Data End" not in c.stderr and "cut inside a record" not in c.stderr:
    fail(f"convert did not report the killed file's end: {c.stderr}")
f = check(w("fixed.mcap"), "--expect-scans", str(s["scans"]))
print(f"SIGKILL after 2 s: {s['scans']} scans readable, none missing; convert rewrote it with a summary ({f['chunks']} chunks)")

# 4. Cuts and damage.
data = open(w("raw.mcap"), "rb").read()
sizes = set()
for cut in [9, 30, len(data) // 7, len(data) // 3, len(data) // 2, len(data) - 40, len(data) - 1]:
    path = w("cut.mcap")
    open(path, "wb").write(data[:cut])
    r = subprocess.run([exe, "convert", path, w("cut.csv")], capture_output=True, text=True)
    if r.returncode not in (0, 1) or ("cut" not in r.stderr and "without" not in r.stderr and "Header" not in r.stderr):
        fail(f"cut at {cut}: exit {r.returncode}: {r.stderr}")
    if r.returncode == 0:
        n = sum(1 for _ in open(w("cut.csv"))) - 1
        if open(w("cut.csv"), "rb").read() != ref[:len(open(w("cut.csv"), "rb").read())]:
            fail(f"cut at {cut}: the scans read are not the file's first ones")
        sizes.add(n)
bad = bytearray(data)
bad[len(bad) // 2] ^= 0x40
open(w("bad.mcap"), "wb").write(bytes(bad))
r = subprocess.run([exe, "convert", w("bad.mcap"), w("bad.csv")], capture_output=True, text=True)
if r.returncode != 1 or "damaged" not in r.stderr:
    fail(f"a flipped byte: exit {r.returncode}: {r.stderr}")
if os.path.exists(w("bad.csv")):
    fail("a refused convert left its output")
print(f"cuts read to the last whole chunk ({sorted(sizes)} scans); a flipped byte refused: {r.stderr.strip()}")

# 5. Rotation.
g = graph("rot.yaml", sim + f"  raw: {{plugin: mcap, input: acquire, path: {w('rot.mcap')}, max_file_mb: 0.5, chunk_kib: 64}}\n")
run([exe, "run", g, "--scans", "10000", "--quiet"])
files = sorted(glob.glob(w("rot_*.mcap")))
if len(files) < 3:
    fail(f"rotation at 1 MB gave {files}")
total, last = 0, -1
for f in files:
    s = check(f)
    if s["first"] != last + 1 or s["gaps"]:
        fail(f"{f}: scans {s['first']}..{s['last']} after {last}")
    last, total = s["last"], total + s["scans"]
if total != 10000:
    fail(f"rotated files hold {total} scans, expected 10000")
print(f"rotation: {len(files)} files of at most ~0.5 MB, each whole, together scans 0..9999")
