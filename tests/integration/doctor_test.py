#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""strainflow doctor against machines made wrong on purpose:

    doctor_test.py STRAINFLOW ROBOT WORKDIR

- a plugin folder others may write to: FAIL naming it (the loader's rule);
- a UDP board port another process holds: FAIL with who to ask (ss);
- a Modbus module that does not answer: FAIL; one that does (a listening
  socket here): ok;
- a serial port that is missing, not a terminal, or held by another
  process: FAIL naming it (and the pid); the board emulator's pty: ok;
- priority: fifo:10 and lock_memory: true without the capabilities or the
  limits (ulimit -r 0, ulimit -l 64 KiB): two FAILs with the fix (the
  drop-in); with root's capabilities: ok;
- CYCLONEDDS_URI naming an interface this machine lacks: FAIL; lo: ok;
- a recording sink on a 2 MiB tmpfs at 10 kHz: FAIL (minutes of room);
- the machine's wake-up lateness, measured for a second with the driver's
  priority: its quantiles in order, 10000 wakes, the second spent; the
  priority named when given, and named refused when it is not allowed;
- exit 1 when anything failed, 0 otherwise, 2 for a graph that is refused.
"""
import os
import re
import shutil
import socket
import subprocess
import sys
import time

exe, robot, work = sys.argv[1:4]
board = sys.argv[4] if len(sys.argv) > 4 else None  # serial_board, the serial driver's emulated board
if os.geteuid() != 0:
    print("SKIP: the doctor test makes users' limits, mounts and sockets as root")
    sys.exit(77)
robot = os.path.abspath(robot)
exe = os.path.abspath(exe)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
os.chmod(work, 0o755)
failures = []


def w(n):
    return os.path.join(work, n)


def check(cond, msg):
    if not cond:
        failures.append(msg)
        print("FAIL:", msg, file=sys.stderr)


def doctor(name, body, env=None, nocaps=False, limits=(), top=""):
    path = w(name + ".yaml")
    open(path, "w").write(f"robot: {robot}\n{top}nodes:\n{body}")
    os.chmod(path, 0o644)
    cmd = [exe, "doctor", path]
    if nocaps:
        # Root without capabilities (the bounding set emptied, so the exec
        # gains none): the limits alone then decide, as for any user, and
        # the binary, plugins and files stay reachable wherever the tree is.
        cmd = ["prlimit", *limits, "--", "setpriv", "--bounding-set=-all", "--inh-caps=-all", "--ambient-caps=-all", *cmd]
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **(env or {})})
    r.seconds = time.monotonic() - t0
    print(f"--- {name}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    return r


def wakeup(r):
    """The wake-up line's settings and (p50, p99, max) in us, checked."""
    m = re.search(r"(ok|warn) +wake-up lateness of this machine, a thread sleeping to 10 kHz deadlines for 1 s "
                  r"\(([^)]*)\): p50 ([0-9.]+) (us|ms), p99 ([0-9.]+) (us|ms), max ([0-9.]+) (us|ms) \((\d+) wakes\)",
                  r.stdout)
    if not m:
        check(False, "no wake-up lateness line")
        return "", (0, 0, 0)
    us = lambda v, u: float(v) * (1000 if u == "ms" else 1)
    q = (us(m[3], m[4]), us(m[5], m[6]), us(m[7], m[8]))
    check(q[0] <= q[1] <= q[2] and int(m[9]) == 10000, f"wake-up quantiles {q} out of order, or {m[9]} wakes")
    check(r.seconds >= 1.0, f"doctor took {r.seconds:.2f} s, less than the second of wake-ups it reports")
    # Warn above 1 ms: the printed max is rounded ("1.00 ms" is 995-1005 us),
    # so within half its last digit of 1 ms either answer is right.
    digits = len(m[7].split(".")[1]) if "." in m[7] else 0
    half = 0.5 * 10 ** -digits * (1000 if m[8] == "ms" else 1)
    if abs(q[2] - 1000) > half:
        check((m[1] == "warn") == (q[2] > 1000), f"wake-up max {q[2]} us reported as {m[1]}")
    return m[2], q


free_port = lambda kind: (lambda s: (s.bind(("127.0.0.1", 0)), s.getsockname()[1], s.close())[1])(socket.socket(socket.AF_INET, kind))

# A plugin folder others may write to.
bad = w("plugins")
os.makedirs(bad)
build_plugins = None
for d in [os.path.join(os.path.dirname(exe), "..", "lib", "strainflow", "plugins"), "/usr/lib/x86_64-linux-gnu/strainflow/plugins"]:
    if os.path.exists(os.path.join(d, "sf_null.so")):
        build_plugins = d
        break
shutil.copy(os.path.join(build_plugins, "sf_null.so"), os.path.join(bad, "sf_spare.so"))
os.chmod(bad, 0o777)
r = doctor("plugins", "  acquire: {plugin: sim}\n  out: {plugin: null, input: acquire}\n", top=f"plugin_path: [{bad}]\n")
check(r.returncode == 1 and "FAIL  plugin folder " + bad in r.stdout and "chmod go-w" in r.stdout,
      "a world-writable plugin folder is not reported")

# A UDP port someone else holds.
held = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
held.bind(("127.0.0.1", 0))
port = held.getsockname()[1]
r = doctor("udp", f"  acquire: {{plugin: udp, bind: 127.0.0.1, port: {port}, channels: [t, l2_s1_g1]}}\n"
                  f"  out: {{plugin: null, input: acquire}}\n")
check(r.returncode == 1 and f"UDP 127.0.0.1:{port} cannot be bound" in r.stdout and "ss -ulpn" in r.stdout,
      "a UDP port in use is not reported")
held.close()
r = doctor("udp_free", f"  acquire: {{plugin: udp, bind: 127.0.0.1, port: {port}, channels: [t, l2_s1_g1]}}\n"
                       f"  out: {{plugin: null, input: acquire}}\n")
check(r.returncode == 0 and "is free to receive" in r.stdout, "a free UDP port is not ok")
how, _ = wakeup(r)
check(how.startswith("SCHED_OTHER,"), f"the wake-up probe of an ordinary driver ran as {how!r}")

# Modbus: nobody there, then a listener.
dead = free_port(socket.SOCK_STREAM)
r = doctor("modbus", f"  acquire: {{plugin: modbus, host: 127.0.0.1, port: {dead}, channels: [l2_s1_g1]}}\n"
                     f"  out: {{plugin: null, input: acquire}}\n")
check(r.returncode == 1 and "does not answer" in r.stdout, "a Modbus module that does not answer is not reported")
lst = socket.socket()
lst.bind(("127.0.0.1", 0))
lst.listen(1)
r = doctor("modbus_up", f"  acquire: {{plugin: modbus, host: 127.0.0.1, port: {lst.getsockname()[1]}, channels: [l2_s1_g1]}}\n"
                        f"  out: {{plugin: null, input: acquire}}\n")
check(r.returncode == 0 and "answers" in r.stdout, "a Modbus module that answers is not ok")
lst.close()

# A serial board: missing, a plain file, the emulator's pty, held by another process.
serial = lambda dev: f"  acquire: {{plugin: serial, device: {dev}, channels: [a]}}\n  out: {{plugin: null, input: acquire}}\n"
r = doctor("serial_missing", serial(w("nosuch.tty")))
check(r.returncode == 1 and f"FAIL  driver acquire: serial port {w('nosuch.tty')}: No such file" in r.stdout
      and "/dev/serial/by-id" in r.stdout, "a missing serial port is not reported")
open(w("plain.tty"), "w").close()
r = doctor("serial_file", serial(w("plain.tty")))
check(r.returncode == 1 and "is not a terminal device" in r.stdout, "a serial port that is a file is not reported")
if board:
    link = w("board.tty")
    emu = subprocess.Popen([board, "--link", link, "--scans", "0"])
    for _ in range(400):
        if os.path.islink(link):
            break
        time.sleep(0.005)
    r = doctor("serial_ok", serial(link))
    check(r.returncode == 0 and f"ok    driver acquire: serial port {link} can be opened (group" in r.stdout,
          "a serial port that is free is not ok")
    holder = open(link, "rb", buffering=0)
    r = doctor("serial_held", serial(link))
    check(r.returncode == 1 and f"is held by pid {os.getpid()} (" in r.stdout, "a serial port held by a process is not named")
    holder.close()
    emu.kill()
    emu.wait()

# Real-time priority and locked memory, for a user without them and for root.
rt = "  acquire: {plugin: sim, priority: fifo:10}\n  out: {plugin: null, input: acquire}\n"
r = doctor("rt_nocaps", rt, nocaps=True, limits=("--rtprio=0:0", "--memlock=65536:65536"), top="lock_memory: true\n")
check(r.returncode == 1 and "priority fifo:10 is not allowed" in r.stdout and "realtime.conf (LimitRTPRIO)" in r.stdout
      and "lock_memory: true, but ulimit -l" in r.stdout, "missing real-time and memory-lock limits are not reported")
r = doctor("rt_root", rt, top="lock_memory: true\n")
check("ok    priority fifo:10: allowed" in r.stdout and "ok    lock_memory: allowed (CAP_IPC_LOCK)" in r.stdout,
      "root's real-time priority and memory lock are not ok")
how, _ = wakeup(r)
check(how.startswith("SCHED_FIFO 10,"), f"the wake-up probe of a fifo:10 driver ran as {how!r}")
r = doctor("rt_nocaps_wakeup", rt, nocaps=True, limits=("--rtprio=0:0",))
how, _ = wakeup(r)
check(how.startswith("SCHED_OTHER,") and "; refused: priority fifo:10: " in how, f"a refused fifo:10 probe ran as {how!r}")

# DDS interfaces.
dds = "  acquire: {plugin: sim}\n  out: {plugin: dds, input: acquire, topic: raw, domain: 63}\n"
xml = lambda iface: f"<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"{iface}\"/></Interfaces></General></Domain></CycloneDDS>"
r = doctor("dds_bad", dds, env={"CYCLONEDDS_URI": xml("nosuch0")})
check(r.returncode == 1 and "interface nosuch0 is not on this machine" in r.stdout, "a missing DDS interface is not reported")
r = doctor("dds_lo", dds, env={"CYCLONEDDS_URI": xml("lo")})
check("ok    CYCLONEDDS_URI: interface lo is up" in r.stdout, "lo is not ok as a DDS interface")

# A recording on a disk with minutes of room.
small = w("small")
os.makedirs(small)
if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", small]).returncode == 0:
    try:
        r = doctor("disk", f"  acquire: {{plugin: sim, rate_hz: 10000}}\n"
                           f"  rec: {{plugin: record, input: acquire, path: {small}/run.sfrec}}\n")
        check(r.returncode == 1 and "minutes at 10000 scans/s" in r.stdout and "FAIL  node rec" in r.stdout,
              "a recording disk with minutes of room is not reported")
    finally:
        subprocess.run(["umount", small])
else:
    print("(no tmpfs mount here: the disk check is not exercised)")

# A refused graph: exit 2, as validate.
r = doctor("refused", "  acquire: {plugin: sim, rate_hx: 5}\n  out: {plugin: null, input: acquire}\n")
check(r.returncode == 2 and "rate_hx" in r.stderr, "a refused graph does not exit 2")

if failures:
    sys.exit(1)
print("doctor: every machine fault named with its fix")
