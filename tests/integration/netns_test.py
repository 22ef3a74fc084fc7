#!/usr/bin/python3
"""Acquisition, estimation and a subscriber on three separate network
stacks: network namespaces of this test's own, each joined by a veth pair
to a bridge in a fourth, on a private subnet; Cyclone DDS configured from
pipeline_configs/cyclonedds-two-hosts.xml with each host's address and its
peers. dds_acquire.yaml runs in one, dds_estimate.yaml in the second,
`strainflow echo state` in the third: every sequence number arrives once
and in order across the bridge. Everything the test made is removed at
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
except RuntimeError as e:
    print(f"SKIP: cannot create network namespaces here ({e}); this test needs root and CAP_SYS_ADMIN")
    sys.exit(77)
made.append(br)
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
# this host's address and every host as a peer.
template = open(os.path.join(configs, "cyclonedds-two-hosts.xml")).read()
peers = "".join(f'<Peer address="{a}"/>' for a in hosts.values())
env = {}
for name, addr in hosts.items():
    xml = re.sub(r'<NetworkInterface address="[^"]*"/>', f'<NetworkInterface address="{addr}"/>', template)
    xml = re.sub(r"<Peers>.*?</Peers>", f"<Peers>{peers}</Peers>", xml, flags=re.S)
    path = os.path.join(work, f"cyclone-{name}.xml")
    open(path, "w").write(xml)
    env[name] = {**os.environ, "CYCLONEDDS_URI": f"file://{path}"}


def spawn(name, args, out):
    return subprocess.Popen(["ip", "netns", "exec", f"{tag}-{name}", exe, *args], env=env[name],
                            stdout=open(out, "w"), stderr=subprocess.STDOUT)


part = ["--partition", f"sfnet-{os.getpid()}"]
setp = lambda nodes: sum((["--set", f"nodes.{n}.partition=sfnet-{os.getpid()}"] for n in nodes), [])
csv = os.path.join(work, "echo.csv")
log = lambda n: os.path.join(work, f"{n}.log")
echo = subprocess.Popen(["ip", "netns", "exec", f"{tag}-echo", exe, "echo", "state", "--csv", "--count", "3000",
                         "--timeout", "40", *part], env=env["echo"], stdout=open(csv, "w"), stderr=open(log("echo"), "w"))
est = spawn("est", ["run", os.path.join(configs, "dds_estimate.yaml"), "--quiet", "--duration", "60",
                    "--set", "nodes.publish.wait_readers=1", *setp(["acquire", "publish"])], log("estimate"))
time.sleep(0.5)
acq = spawn("acq", ["run", os.path.join(configs, "dds_acquire.yaml"), "--quiet", "--scans", "3000",
                    "--set", "nodes.acquire.rate_hz=2000", "--set", "nodes.publish.wait_readers=1", *setp(["publish"])],
            log("acquire"))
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
    fail(f"acquisition exited {rc_acq}: {text('acquire')}")
if rc_echo != 0:
    fail(f"echo exited {rc_echo}: {text('echo')} / {text('estimate')}")
seqs = [int(l.split(",")[1]) for l in open(csv).read().splitlines()[1:]]
if seqs != list(range(3000)):
    fail(f"echo received {len(seqs)} scans, not 0..2999 once each in order: {text('echo')}")
if "gaps 0 (0 scans missing), out of order or repeated 0" not in text("echo"):
    fail(f"echo reported: {text('echo')}")
# The traffic crossed the bridge: its ports counted packets.
stats = sh("ip", "-n", br, "-s", "link", "show", f"{tag}acqb").stdout
rx = int(re.search(r"RX:.*?\n\s*(\d+)\s+(\d+)", stats).group(2))
if rx < 100:
    fail(f"the acquisition host's bridge port saw {rx} packets: did the data cross the network?")
print(f"3 hosts on {subnet}.0/24 through a bridge: 3000 scans acquired on {hosts['acq']}, estimated on "
      f"{hosts['est']}, every sequence number once and in order at {hosts['echo']}; {rx} packets through the "
      "acquisition host's port")
