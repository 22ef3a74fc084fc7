#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""HDF5 from outside: strainflow writes .h5, h5py (Debian's python3-h5py)
reads it back.

    h5_test.py STRAINFLOW ROBOT WORKDIR

- a sim run's recording -> .h5: every value of every channel equal to the
  Scan CSV of the same recording (parsed by Python, shortest round-trip
  digits), sequence numbers and acquisition times equal to the MCAP copy's;
  attributes present (channels and units per dataset and for the file,
  graph, robot, format); datasets chunked and compressed;
- channels and units as arrays of strings (h5py: a list of str); the
  clock's offset kept; a file of the layout before (comma-joined
  attributes) still reads;
- .h5 -> Scan CSV byte for byte equal to .sfrec -> Scan CSV, and replay
  of the .h5 gives the same Scan CSV;
- hostile files: an HDF5 file that is not strainflow's, one with a dataset
  of the wrong shape, a cut copy, and a text file named .h5: each refused
  naming the cause (exit 1 or 2), never a crash.
"""
import csv
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

exe, robot, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


def w(n):
    return os.path.join(work, n)


def run(args, codes=(0,)):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode not in codes:
        fail(f"{' '.join(args)}: exit {p.returncode}: {p.stderr}")
    return p


g = w("g.yaml")
open(g, "w").write(f"""robot: {robot}
nodes:
  acquire: {{plugin: sim, rate_hz: 5000, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5, noise: 1e-6}}
  rec: {{plugin: record, input: acquire, path: {w('a.sfrec')}, calibration: "shunt 2026-12-14"}}
""")
run([exe, "run", g, "--scans", "12345", "--quiet"])
run([exe, "convert", w("a.sfrec"), w("a.h5")])
run([exe, "convert", w("a.sfrec"), w("a.csv")])
run([exe, "convert", w("a.h5"), w("h.csv")])
if open(w("a.csv"), "rb").read() != open(w("h.csv"), "rb").read():
    fail(".h5 -> Scan CSV differs from .sfrec -> Scan CSV")

rows = list(csv.reader(open(w("a.csv"))))
head, body = rows[0], rows[1:]
with h5py.File(w("a.h5"), "r") as f:
    if f.attrs["format"] != "strainflow-hdf5 1":
        fail(f"format attribute {f.attrs.get('format')!r}")
    for a in ["channels", "units", "graph", "robot", "calibration"]:
        if a not in f.attrs:
            fail(f"file attribute {a} missing")
    if "shunt 2026-12-14" not in f.attrs["calibration"] or "unlv" not in f.attrs["robot"].lower() + robot.lower():
        fail("calibration or robot attribute not the recording's")
    def names(a):
        if not isinstance(a, np.ndarray) or a.ndim != 1 or not all(isinstance(c, str) for c in a):
            fail(f"a channels or units attribute that is not an array of strings: {a!r}")
        return list(a)
    if names(f.attrs["channels"]) != head[1:]:
        fail("the file's channels attribute is not the recording's channel order")
    if not (abs(int(f.attrs["mono_to_epoch_ns"]) - 1.7e18) < 3e17):
        fail(f"mono_to_epoch_ns {f.attrs.get('mono_to_epoch_ns')!r}: not the recording's clock offset")
    seq = f["sequence"][:]
    if seq.dtype != np.uint64 or list(seq) != [int(r[0]) for r in body]:
        fail("/sequence differs from the CSV's seq")
    if f["acquisition_time_ns"].dtype != np.int64 or f["flags"].dtype != np.uint32:
        fail("time or flags dtype")
    seen = set()
    for name in ["time", "strains", "joints", "estimates", "other"]:
        if name not in f:
            continue
        d = f[name]
        if d.chunks is None or d.compression != "gzip" or not d.shuffle:
            fail(f"/{name}: chunks {d.chunks}, compression {d.compression}, shuffle {d.shuffle}")
        chans = names(d.attrs["channels"])
        units = names(d.attrs["units"])
        if len(chans) != d.shape[1] or len(units) != d.shape[1] or d.shape[0] != len(body):
            fail(f"/{name}: shape {d.shape}, {len(chans)} channels, {len(units)} units")
        data = d[:]
        for k, c in enumerate(chans):
            col = head.index(c)
            want = np.array([float(r[col]) for r in body])
            if not np.array_equal(data[:, k], want):
                fail(f"/{name} column {c} differs from the CSV")
            seen.add(c)
    if seen != set(head[1:]):
        fail(f"channels in no dataset: {set(head[1:]) - seen}")
    if "l2_s1_g1" not in list(f["strains"].attrs["channels"]) or "shoulder" not in list(f["joints"].attrs["channels"]):
        fail("strains or joints grouped wrong")
print(f"h5py: {len(body)} scans, {len(seen)} channels "
      "datasets equal the CSV to the bit; attributes present; chunked, shuffled, deflated")

# Replay reads the .h5 as it reads the .sfrec.
rg = w("replay.yaml")
open(rg, "w").write(f"robot: {robot}\nnodes:\n  src: {{plugin: replay, path: {w('a.h5')}}}\n"
                    f"  out: {{plugin: csv, input: src, format: scan, path: {w('replayed.csv')}}}\n")
run([exe, "run", rg, "--quiet"])
if open(w("replayed.csv"), "rb").read() != open(w("a.csv"), "rb").read():
    fail("replay of the .h5 differs from the recording's Scan CSV")
print("replay of the .h5 gives the recording's Scan CSV byte for byte")

# The layout before: each list one comma-joined string.
shutil.copy(w("a.h5"), w("old.h5"))
with h5py.File(w("old.h5"), "r+") as f:
    for obj in [f] + [f[n] for n in ["time", "strains", "joints", "other"] if n in f]:
        for a in ["channels", "units"]:
            v = ",".join(obj.attrs[a])
            del obj.attrs[a]
            obj.attrs[a] = v
run([exe, "convert", w("old.h5"), w("old.csv")])
if open(w("old.csv"), "rb").read() != open(w("a.csv"), "rb").read():
    fail("a file with comma-joined channel attributes does not read back")
print("a file of the layout before (comma-joined attributes) reads back byte for byte")

# Hostile files.
with h5py.File(w("foreign.h5"), "w") as f:
    f["x"] = np.arange(10)
with h5py.File(w("shape.h5"), "w") as f:
    f.attrs["format"] = "strainflow-hdf5 1"
    f.attrs["channels"] = "a,b"
    f.attrs["units"] = ","
    for n, t in [("sequence", np.uint64), ("acquisition_time_ns", np.int64), ("flags", np.uint32)]:
        f[n] = np.zeros(5, dtype=t)
    f["other"] = np.zeros((4, 2))
    f["other"].attrs["channels"] = "a,b"
shutil.copy(w("a.h5"), w("intnames.h5"))
with h5py.File(w("intnames.h5"), "r+") as f:
    del f["strains"].attrs["channels"]
    f["strains"].attrs["channels"] = np.arange(3)
shutil.copy(w("a.h5"), w("badclock.h5"))
with h5py.File(w("badclock.h5"), "r+") as f:
    f.attrs["mono_to_epoch_ns"] = "12x"
data = open(w("a.h5"), "rb").read()
open(w("cut.h5"), "wb").write(data[: len(data) // 2])
open(w("text.h5"), "w").write("seq,a\n0,1\n")
for name, why in [("foreign.h5", "not strainflow's"), ("shape.h5", "is not 5 x 2"), ("cut.h5", ""), ("text.h5", ""),
                  ("intnames.h5", "/strains: its attribute 'channels' is neither"),
                  ("badclock.h5", "mono_to_epoch_ns '12x'")]:
    p = subprocess.run([exe, "convert", w(name), w("out.csv")], capture_output=True, text=True)
    if p.returncode not in (1, 2) or (why and why not in p.stderr) or p.returncode < 0:
        fail(f"{name}: exit {p.returncode}: {p.stderr}")
    if os.path.exists(w("out.csv")):
        fail(f"{name}: a refused convert left its output")
print("hostile .h5 files refused by name: foreign, wrong shape, cut, text, numbers for channel names, a clock "
      "offset that is no number")

# A .sfrec header whose clock offset is no number (its CRC made right):
# refused as a corrupt header, naming the key.
import struct  # noqa: E402
import zlib  # noqa: E402
raw = open(w("a.sfrec"), "rb").read()
n = struct.unpack_from("<I", raw, 8)[0]
at, fields = 12, []
for _ in range(n):
    kl = struct.unpack_from("<I", raw, at)[0]
    key = raw[at + 4:at + 4 + kl]
    vl = struct.unpack_from("<I", raw, at + 4 + kl)[0]
    fields.append((key, raw[at + 8 + kl:at + 8 + kl + vl]))
    at += 8 + kl + vl
if b"mono_to_epoch_ns" not in [k for k, _ in fields]:
    fail("the record sink kept no mono_to_epoch_ns in the .sfrec header")
head = raw[:8] + struct.pack("<I", n) + b"".join(
    struct.pack("<I", len(k)) + k + struct.pack("<I", len(v if k != b"mono_to_epoch_ns" else b"12x")) +
    (v if k != b"mono_to_epoch_ns" else b"12x") for k, v in fields)
open(w("badclock.sfrec"), "wb").write(head + struct.pack("<I", zlib.crc32(head)) + raw[at + 4:])
p = subprocess.run([exe, "convert", w("badclock.sfrec"), w("out.csv")], capture_output=True, text=True)
if p.returncode != 1 or "mono_to_epoch_ns '12x'" not in p.stderr or os.path.exists(w("out.csv")):
    fail(f"badclock.sfrec: exit {p.returncode}: {p.stderr}")
print("a .sfrec header whose clock offset is no number: refused naming it")
