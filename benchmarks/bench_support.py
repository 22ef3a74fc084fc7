# SPDX-License-Identifier: Apache-2.0
"""What the Python benchmarks share: the strainflow binary and a sim
recording to work on."""
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROBOT = os.path.join(HERE, "..", "pipeline_configs", "robots", "unlv_three_link.yaml")  # the numpy peer reads its numbers in this form


def strainflow_exe():
    """argv[1], else the build's binary."""
    return sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "build", "bin", "strainflow")


def sim_recording(exe, folder, scans, extra=""):
    """A .sfrec of `scans` scans of the sim at max rate (`extra`: more sim
    parameters, e.g. ", noise: 1e-6"), written in `folder`; its path."""
    g = os.path.join(folder, "rec.yaml")
    rec = os.path.join(folder, "rec.sfrec")
    with open(g, "w") as f:
        f.write(f"robot: {ROBOT}\nnodes:\n  acquire: {{plugin: sim, rate_hz: max, motion: sine{extra}}}\n"
                f"  rec: {{plugin: record, input: acquire, path: {rec}, sync_s: 10}}\n")
    subprocess.run([exe, "run", g, "--scans", str(scans), "--quiet"], check=True, capture_output=True)
    return rec
