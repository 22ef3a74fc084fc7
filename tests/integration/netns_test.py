#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Acquisition, estimation and a subscriber on three separate network
stacks: network namespaces of this test's own, each joined by a veth pair
to a bridge in a fourth, on a private subnet; Cyclone DDS configured from
pipeline_configs/cyclonedds-two-hosts.xml with each host's address and its
peers. dds_acquire.yaml runs in one, dds_estimate.yaml in the second,
`strainflow echo state` in the third: every sequence number arrives once
and in order across the bridge, also with 1% of the acquisition host's
packets lost (reliable); best effort with 5% lost loses scans and both the
estimator and echo count the gaps exactly. Everything the test made is removed at
the end (and on failure); without the right to make namespaces it exits
77 (CTest: skipped) saying why.

    netns_test.py STRAINFLOW CONFIGS_DIR WORKDIR
"""
import atexit
import os
import re
import shutil
import subprocess
import sys
import time

exe, configs, work = sys.argv[1:4]
tag = f"sf{os.getpid() % 100000}"
subnet = f"10.{200 + os.getpid() % 50}.{os.getpid() % 250}"
hosts = {"acq": f"{subnet}.11", "est": f"{subnet}.12", "echo": f"{subnet}.13"}
made = []


def sh(*args, check=True):
    p = subprocess.run(args, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise RuntimeError(f"{' '.join(args)}: {p.stderr.strip()}")
    return p


def cleanup():
    for ns in reversed(made):
        sh("ip", "netns", "del", ns, check=False)


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


atexit.register(cleanup)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)

# The network: a bridge in its own namespace, a veth from each host to it.
br = f"{tag}-br"
try:
    sh("ip", "netns", "add", br)
    made.append(br)
    # `ip netns exec` remounts / (mount --make-rslave) and /sys: a root
    # without those rights (a container, a chroot) can add a namespace but
    # not run anything in it.
    sh("ip", "netns", "exec", br, "true")
except RuntimeError as e:
    print(f"SKIP: cannot create or enter network namespaces here ({e}); this test needs root with CAP_SYS_ADMIN "
          "and a / it may remount")
    sys.exit(77)
sh("ip", "-n", br, "link", "add", "br0", "type", "bridge")
sh("ip", "-n", br, "link", "set", "br0", "up")
for name, addr in hosts.items():
    ns = f"{tag}-{name}"
    sh("ip", "netns", "add", ns)
    made.append(ns)
    sh("ip", "link", "add", f"{tag}{name}", "type", "veth", "peer", "name", f"{tag}{name}b")
    sh("ip", "link", "set", f"{tag}{name}", "netns", ns)
    sh("ip", "link", "set", f"{tag}{name}b", "netns", br)
    sh("ip", "-n", ns, "link", "set", f"{tag}{name}", "name", "eth0")
    sh("ip", "-n", ns, "addr", "add", f"{addr}/24", "dev", "eth0")
    sh("ip", "-n", ns, "link", "set", "eth0", "up")
    sh("ip", "-n", ns, "link", "set", "lo", "up")
    sh("ip", "-n", br, "link", "set", f"{tag}{name}b", "master", "br0")
    sh("ip", "-n", br, "link", "set", f"{tag}{name}b", "up")

# Each host's Cyclone configuration: the shipped two-host example, with
# this host's address and every host as a peer. The lossy variant of the
# acquisition host's drops 1% of the UDP packets it sends (Cyclone's own
# Internal/Test/XmitLossiness, in tenths of a percent): this kernel has no
# netem qdisc to do it on the veth (see the README).
template = open(os.path.join(configs, "cyclonedds-two-hosts.xml")).read()
peers = "".join(f'<Peer address="{a}"/>' for a in hosts.values())
env = {}


def host_env(name, addr, lossiness=0):
    xml = re.sub(r'<NetworkInterface address="[^"]*"/>', f'<NetworkInterface address="{addr}"/>', template)
    xml = re.sub(r"<Peers>.*?</Peers>", f"<Peers>{peers}</Peers>", xml, flags=re.S)
    if lossiness:
        xml = xml.replace("<Internal>", f"<Internal><Test><XmitLossiness>{lossiness}</XmitLossiness></Test>")
    path = os.path.join(work, f"cyclone-{name}{'-lossy' if lossiness else ''}.xml")
    open(path, "w").write(xml)
    return {**os.environ, "CYCLONEDDS_URI": f"file://{path}"}


for name, addr in hosts.items():
    env[name] = host_env(name, addr)
lossy_acq = host_env("acq", hosts["acq"], lossiness=10)
# Best effort at 1% loses a sample in 300 only now and then (the packed
# samples make about 150 data packets): 5% for the phase that counts gaps,
# so that there are gaps to count (none in about 1 run in 5 at 1%).
lossier_acq = host_env("acq", hosts["acq"], lossiness=50)


def spawn(name, args, out, e=None):
    return subprocess.Popen(["ip", "netns", "exec", f"{tag}-{name}", exe, *args], env=e or env[name],
                            stdout=open(out, "w"), stderr=subprocess.STDOUT)


SCANS = 3000


def phase(label, profile, acq_env):
    """dds_acquire -> dds_estimate -> echo across the bridge; returns the
    sequence numbers echo received, echo's report, and the estimator's
    statistics."""
    partition = f"sfnet-{os.getpid()}-{label}"
    setp = lambda nodes: sum((["--set", f"nodes.{n}.partition={partition}"] for n in nodes), [])
    csv = os.path.join(work, f"echo-{label}.csv")
    log = lambda n: os.path.join(work, f"{n}-{label}.log")
    stats = os.path.join(work, f"estimate-{label}.json")
    echo = subprocess.Popen(["ip", "netns", "exec", f"{tag}-echo", exe, "echo", "state", "--csv", "--count", str(SCANS),
                             "--timeout", "8", "--partition", partition], env=env["echo"], stdout=open(csv, "w"),
                            stderr=open(log("echo"), "w"))
    est = spawn("est", ["run", os.path.join(configs, "dds_estimate.yaml"), "--quiet", "--duration", "60",
                        "--stats-json", stats, "--set", f"nodes.acquire.profile={profile}",
                        "--set", "nodes.publish.wait_readers=1", *setp(["acquire", "publish"])], log("estimate"))
    time.sleep(0.5)
    acq = spawn("acq", ["run", os.path.join(configs, "dds_acquire.yaml"), "--quiet", "--scans", str(SCANS),
                        "--set", "nodes.acquire.rate_hz=2000", "--set", "nodes.publish.wait_readers=1",
                        "--set", f"nodes.publish.profile={profile}", "--set", "nodes.publish.scans_per_sample=10",
                        *setp(["publish"])], log("acquire"), acq_env)
    try:
        rc_acq = acq.wait(60)
        rc_echo = echo.wait(60)
    finally:
        for p in (acq, echo, est):
            if p.poll() is None:
                p.send_signal(2)
        est.wait(20)
    text = lambda n: open(log(n)).read()
    if rc_acq != 0:
        fail(f"{label}: acquisition exited {rc_acq}: {text('acquire')}")
    if rc_echo != 0:
        fail(f"{label}: echo exited {rc_echo}: {text('echo')} / {text('estimate')}")
    seqs = [int(l.split(",")[1]) for l in open(csv).read().splitlines()[1:]]
    import json
    st = json.load(open(stats)) if os.path.exists(stats) else {}
    return seqs, text("echo"), st


# 1. A clean network, reliable: every sequence number once, in order.
seqs, report, _ = phase("clean", "reliable", env["acq"])
if seqs != list(range(SCANS)):
    fail(f"clean: echo received {len(seqs)} scans, not 0..{SCANS - 1} once each in order: {report}")
if "gaps 0 (0 scans missing), out of order or repeated 0" not in report:
    fail(f"clean: echo reported: {report}")
# The traffic crossed the bridge: its ports counted packets.
link = sh("ip", "-n", br, "-s", "link", "show", f"{tag}acqb").stdout
rx = int(re.search(r"RX:.*?\n\s*(\d+)\s+(\d+)", link).group(2))
if rx < 100:
    fail(f"the acquisition host's bridge port saw {rx} packets: did the data cross the network?")
print(f"3 hosts on {subnet}.0/24 through a bridge: {SCANS} scans acquired on {hosts['acq']}, estimated on "
      f"{hosts['est']}, every sequence number once and in order at {hosts['echo']}; {rx} packets through the "
      "acquisition host's port")

# 2. 1% of the acquisition host's packets lost, reliable: still everything.
seqs, report, _ = phase("lossy-reliable", "reliable", lossy_acq)
if seqs != list(range(SCANS)):
    fail(f"1% loss, reliable: echo received {len(seqs)} scans, not 0..{SCANS - 1} once each in order: {report}")
print(f"1% packet loss, reliable: all {SCANS} scans once and in order")

# 3. 5% lost, best effort: samples go missing, and the gaps are counted
# exactly: by the estimator (its sink's gap_scans) and by echo, both equal
# to the sequence numbers that are really absent.
seqs, report, st = phase("lossy-best-effort", "sensor", lossier_acq)
if not seqs or seqs != sorted(set(seqs)):
    fail(f"5% loss, best effort: {len(seqs)} scans, not increasing: {report}")
absent = (seqs[-1] - seqs[0] + 1) - len(seqs)
m = re.search(r"gaps (\d+) \((\d+) scans missing\)", report)
echo_missing = int(m.group(2)) if m else -1
sink = [n for n in st.get("nodes", []) if n.get("name") == "publish"]
est_gaps = sink[0]["gap_scans"] if sink else -1
if absent == 0:
    fail(f"5% loss, best effort: nothing was lost ({len(seqs)} scans): was the loss applied? {report}")
if echo_missing != absent or est_gaps != absent:
    fail(f"5% loss, best effort: {absent} sequence numbers absent between {seqs[0]} and {seqs[-1]}, echo counted "
         f"{echo_missing}, the estimator's sink {est_gaps}")
print(f"5% packet loss, best effort: {len(seqs)} of {SCANS} scans arrived; {absent} absent between, counted "
      f"exactly by echo and by the estimator ({est_gaps})")
