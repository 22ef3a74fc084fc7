# SPDX-License-Identifier: Apache-2.0
"""What the MCAP tests share (mcap_test.py, bag_test.py): failing with the
reason, running a command that must exit as expected, and the independent
reader (mcap_check.mjs under node)."""
import subprocess
import sys


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


def run(args, ok=(0,)):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode not in ok:
        fail(f"{' '.join(args)}: exit {p.returncode}: {p.stdout} {p.stderr}")
    return p


def independent(node, script, path, *flags):
    """mcap_check.mjs's output for `path`; a refusal fails the test."""
    p = subprocess.run([node, script, path, *flags], capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"independent reader: {p.stderr.strip()}")
    return p.stdout
