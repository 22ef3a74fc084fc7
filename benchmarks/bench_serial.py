#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""What a serial board costs the host: the serial driver reading the tests'
board emulator (build/bin/serial_board) on a pseudo-terminal, against the
udp driver reading `strainflow udp-send` at the same rate and channel
count, each `strainflow run` of the driver into a null sink. Per run the
strainflow process's CPU time (its threads' time on a CPU, to the ns) from 1 s
into the run to its end, per scan the paced board sent meanwhile (start-
up left out); the two drivers alternate, three rounds, and the median of the
rounds' ratios is printed. Then the pty's ceiling: the binary board
unpaced, the scans a second the driver delivers.

    /usr/bin/python3 benchmarks/bench_serial.py [build/bin/strainflow] [seconds]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from bench_support import ROBOT, strainflow_exe

exe = strainflow_exe()
board = os.path.join(os.path.dirname(os.path.abspath(exe)), "serial_board")
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 4
PORT = 20000 + os.getpid() % 20000


def cpu_s(pid):
    """(the process's, its driver thread's) CPU seconds so far, to the ns
    (/proc/PID/task/TID/schedstat: time on a CPU; the clock ticks of
    /proc/PID/stat are 10 ms, a quarter of what 1 kHz costs in 3 s). The
    engine names each worker by its first node: "sf:acquire"."""
    total = driver = 0
    for t in os.listdir(f"/proc/{pid}/task"):
        try:
            ns = int(open(f"/proc/{pid}/task/{t}/schedstat").read().split()[0])
            name = open(f"/proc/{pid}/task/{t}/comm").read().strip()
        except OSError:  # a thread that ended meanwhile
            continue
        total += ns
        if name == "sf:acquire":
            driver = ns
    return total / 1e9, driver / 1e9


def run(d, node, feeder, rate=None):
    """strainflow run of `node` -> null while `feeder` ("serial" or "udp",
    argv) feeds it; ((process, driver thread) CPU us per scan from 1 s in
    to the end at `rate`, scans delivered, scans/s over the run)."""
    g, st = os.path.join(d, "g.yaml"), os.path.join(d, "s.json")
    with open(g, "w") as f:
        f.write(f"robot: {ROBOT}\nblock_size: 64\nnodes:\n  acquire: {node}\n  out: {{plugin: null, input: acquire}}\n")
    link = os.path.join(d, "board.tty")
    feed = None
    if feeder[0] == "serial":
        feed = subprocess.Popen([board, "--link", link] + feeder[1], stdout=subprocess.DEVNULL)
        while not os.path.islink(link):
            time.sleep(0.005)
    p = subprocess.Popen([exe, "run", g, "--quiet", "--duration", str(seconds + 1), "--stats-json", st],
                         stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    if feeder[0] == "udp":
        time.sleep(0.3)
        feed = subprocess.Popen([exe, "udp-send", "--port", str(PORT)] + feeder[1], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    time.sleep(max(0, t0 + 1.0 - time.monotonic()))
    c0, w0 = cpu_s(p.pid), time.monotonic()
    time.sleep(seconds - 1.0)
    c1, w1 = cpu_s(p.pid), time.monotonic()
    p.wait()
    feed.kill()
    feed.wait()
    if p.returncode != 0:
        sys.exit(f"bench_serial: strainflow run exited {p.returncode} for {node}")
    stats = json.load(open(st))
    n = stats["nodes"][0]
    per_scan = [(b - a) / ((w1 - w0) * rate) * 1e6 if rate else 0 for a, b in zip(c0, c1)]
    return per_scan, n["scans_out"], n["scans_out"] / stats["elapsed_s"]


def names(n):
    return "[" + ", ".join(f"c{i}" for i in range(n)) + "]"


CASES = [
    ("binary int24, 56 channels, 10 kHz", 10000, 56,
     f"{{plugin: serial, device: %s, format: binary, channels: {names(56)}}}", ["--format", "binary"]),
    ("text, 24 channels, 1 kHz", 1000, 24, f"{{plugin: serial, device: %s, channels: {names(24)}, header: none}}",
     ["--format", "text"]),
]

print(f"CPU per scan delivered, serial driver against udp at the same rate ({seconds:g} s runs, 3 alternated "
      "rounds, medians): the strainflow process's, and its driver thread's")
print(f"{'case':36} {'process: serial':>15} {'udp':>6} {'ratio':>6} {'driver: serial':>15} {'udp':>6} {'ratio':>6}")
with tempfile.TemporaryDirectory() as d:
    link = os.path.join(d, "board.tty")
    for title, rate, ch, node, fmt in CASES:
        scans = int(rate * seconds)
        rows = []
        for _ in range(3):
            s, got, _ = run(d, node % link, ("serial", fmt + ["--channels", str(ch), "--rate", str(rate),
                                                          "--scans", str(scans)]), rate)
            if got != scans:
                sys.exit(f"bench_serial: {title}: {got} scans of {scans} arrived")
            u, _, _ = run(d, f"{{plugin: udp, port: {PORT}, channels: {names(ch)}}}",
                          ("udp", ["--channels", str(ch), "--scans-per-packet", "1", "--packets", str(scans),
                                   "--rate", str(rate)]), rate)
            rows.append((s[0], u[0], s[0] / u[0], s[1], u[1], s[1] / u[1] if u[1] else float("nan")))
        m = [statistics.median(r[k] for r in rows) for k in range(6)]
        print(f"{title:36} {m[0]:15.2f} {m[1]:6.2f} {m[2]:6.2f} {m[3]:15.2f} {m[4]:6.2f} {m[5]:6.2f}")
    # The ceiling: the board writes as fast as it and the pty can, for
    # longer than the run (the emulator, one core, may be the limit).
    scans = 50_000_000
    _, got, per_s = run(d, f"{{plugin: serial, device: {link}, format: binary, channels: {names(56)}}}",
                        ("serial", ["--format", "binary", "--channels", "56", "--rate", "1e7", "--scans",
                                    str(scans)]))
    print(f"unpaced binary board, 56 channels: {per_s:.0f} scans/s delivered over a {seconds + 1:g} s run "
          f"({got} scans; the emulator and the driver share the machine's 2 cores)")
