#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""An .h5 of 200,000 channels, as h5py writes one in strainflow's layout
(docs/recordings.md), converted by strainflow within seconds:

    h5_wide_test.py STRAINFLOW WORKDIR

Before, the reader matched each dataset's channel names against the
file's list one by one, quadratically: 20 s of that, and the file was
refused as a stuck libhdf5.
"""
import os
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

exe, work = sys.argv[1:3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
n, rows = 200000, 3
names = [f"c{k}" for k in range(n)]
path = os.path.join(work, "wide.h5")
# (The 1.8 format or later: a channel list over 64 KiB is a dense attribute.)
with h5py.File(path, "w", libver="latest") as f:
    s = h5py.string_dtype()
    f.attrs["format"] = "strainflow-hdf5 1"
    f.attrs["strainflow_version"] = "0.1.0"
    f.attrs["calibration"] = f.attrs["robot"] = f.attrs["graph"] = ""
    f.attrs.create("channels", ["t"] + names, dtype=s)
    f.attrs.create("units", ["s"] + [""] * n, dtype=s)
    f["sequence"] = np.arange(rows, dtype="<u8")
    f["acquisition_time_ns"] = np.arange(rows, dtype="<i8") * 1000000
    f["flags"] = np.zeros(rows, dtype="<u4")
    t = f.create_dataset("time", data=np.arange(rows, dtype="<f8").reshape(rows, 1) * 1e-3)
    t.attrs.create("channels", ["t"], dtype=s)
    t.attrs.create("units", ["s"], dtype=s)
    o = f.create_dataset("other", data=np.tile(np.arange(n, dtype="<f8"), (rows, 1)))
    o.attrs.create("channels", names, dtype=s)
    o.attrs.create("units", [""] * n, dtype=s)
t0 = time.monotonic()
r = subprocess.run([exe, "convert", path, os.path.join(work, "wide.sfrec")], capture_output=True, text=True)
took = time.monotonic() - t0
print(r.stdout + r.stderr)
if r.returncode != 0 or f"{rows} scans" not in r.stderr + r.stdout:
    print(f"FAIL: convert exit {r.returncode}", file=sys.stderr)
    sys.exit(1)
if took > 15:
    print(f"FAIL: {took:.1f} s to read {n} channels", file=sys.stderr)
    sys.exit(1)
print(f"h5_wide: {n} channels, {rows} scans read in {took:.2f} s")
