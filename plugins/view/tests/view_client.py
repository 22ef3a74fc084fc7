#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Tests of the view sink from outside, as a client that shares no code with
the page: the Foxglove WebSocket protocol (python3-websockets), HTTP, the
Prometheus text (promtool), and slow and vanishing clients.

    view_client.py SCENARIO STRAINFLOW ROBOT WORKDIR

Each scenario runs `strainflow run` on a sim graph with a view node on a
free port (port 0, the URL read back from url_file) and checks what a
client sees against what the same run wrote to its CSV and --stats-json."""
import asyncio
import csv
import json
import math
import os
import re
import shutil
import socket
import struct
import subprocess
import sys
import time
import urllib.error
import urllib.request

import websockets

SUBPROTOCOL = "foxglove.websocket.v1"


def fail(msg):
    print("FAIL:", msg, file=sys.stderr)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


class Run:
    """strainflow run GRAPH in the background, with a view node."""

    def __init__(self, exe, robot, work, name, view="", sim="rate_hz: 1000", args=(), nodes=None):
        self.work = os.path.join(work, name)
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)
        self.url_file = os.path.join(self.work, "url")
        self.csv = os.path.join(self.work, "estimate.csv")
        self.stats = os.path.join(self.work, "stats.json")
        graph = os.path.join(self.work, "graph.yaml")
        view_node = f"{{plugin: view, port: 0, url_file: {self.url_file}{', ' + view if view else ''}"
        nodes = nodes or f"""  acquire:   {{plugin: sim, {sim}, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5}}
  filter:    {{plugin: condition, input: acquire}}
  shape:     {{plugin: lagrange, input: filter}}
  rbme:      {{plugin: chain, input: shape}}
  transform: {{plugin: global, input: rbme}}
  csv:       {{plugin: csv, input: transform, path: {{csv}}}}
  view:      {{view, input: transform}}
"""
        with open(graph, "w") as f:
            f.write(f"robot: {robot}\nnodes:\n" + nodes.replace("{csv}", self.csv).replace("{view", view_node))
        self.log = open(os.path.join(self.work, "log"), "w+")
        self.p = subprocess.Popen([exe, "run", graph, "--quiet", "--stats-json", self.stats, *args],
                                  stdout=self.log, stderr=subprocess.STDOUT)
        t0 = time.time()
        while not (os.path.exists(self.url_file) and open(self.url_file).read().endswith("\n")):
            if self.p.poll() is not None or time.time() - t0 > 20:
                fail(f"{name}: the view never came up: {self.output()}")
            time.sleep(0.05)
        self.url = open(self.url_file).read().strip()
        self.port = int(re.search(r":(\d+)/$", self.url).group(1))
        self.ws = f"ws://127.0.0.1:{self.port}/"

    def output(self):
        self.log.flush()
        self.log.seek(0)
        return self.log.read()

    def wait(self, timeout=60):
        try:
            rc = self.p.wait(timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            fail(f"strainflow did not finish within {timeout} s: {self.output()}")
        check(rc == 0, f"strainflow exited {rc}: {self.output()}")
        return json.load(open(self.stats))

    def rows(self):
        """The run's CSV rows by seq."""
        with open(self.csv) as f:
            return {int(r["seq"]): r for r in csv.DictReader(f)}

    def http(self, path, method="GET"):
        req = urllib.request.Request(self.url.rstrip("/") + path, method=method)
        try:
            with urllib.request.urlopen(req, timeout=5) as r:
                return r.status, r.headers.get("Content-Type", ""), r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.headers.get("Content-Type", ""), e.read()


def frame(data):
    """A Message Data frame: opcode, subscription id, timestamp, payload."""
    check(isinstance(data, bytes) and len(data) >= 13, f"binary frame too short: {data!r:.80}")
    op, sub, ts = struct.unpack_from("<BIQ", data)
    check(op == 1, f"binary opcode {op}, expected 1 (Message Data)")
    return sub, ts, json.loads(data[13:])


async def recv_json(ws, timeout=5):
    while True:
        m = await asyncio.wait_for(ws.recv(), timeout)
        if isinstance(m, str):
            return json.loads(m)


async def handshake(url):
    ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=2**24)
    check(ws.subprotocol == SUBPROTOCOL, f"server chose subprotocol {ws.subprotocol!r}")
    info = json.loads(await ws.recv())
    check(info["op"] == "serverInfo", f"first message {info['op']}, expected serverInfo")
    check(isinstance(info["capabilities"], list), "serverInfo without capabilities")
    adv = json.loads(await ws.recv())
    check(adv["op"] == "advertise", f"second message {adv['op']}, expected advertise")
    return ws, {c["topic"]: c for c in adv["channels"]}


# ---- scenarios ---------------------------------------------------------------

async def protocol(run):
    ws, ch = await handshake(run.ws)
    for topic in ["/eecp", "/tips", "/joints", "/strains", "/arm", "/scene", "/tf", "/stats"]:
        check(topic in ch, f"channel {topic} not advertised (got {sorted(ch)})")
        c = ch[topic]
        check(c["encoding"] == "json" and c["schemaEncoding"] == "jsonschema", f"{topic}: {c['encoding']}")
        json.loads(c["schema"])  # a JSON schema is JSON
    check(ch["/scene"]["schemaName"] == "foxglove.SceneUpdate", "scene schema name")
    check(ch["/tf"]["schemaName"] == "foxglove.FrameTransform", "tf schema name")
    strains = json.loads(ch["/strains"]["schema"])["properties"]
    check("l2_s1_g1" in strains and "l3_rn_e90" in strains, "strain channels missing from the schema")

    ids = {"/eecp": 7, "/stats": 9, "/scene": 11}
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
        {"id": i, "channelId": ch[t]["id"]} for t, i in ids.items()]}))
    got = {i: [] for i in ids.values()}
    t0 = time.time()
    while time.time() - t0 < 3:
        m = await asyncio.wait_for(ws.recv(), 5)
        if isinstance(m, str):
            continue
        sub, ts, payload = frame(m)
        check(sub in got, f"frame for subscription {sub}, which we never made")
        check(abs(ts / 1e9 - time.time()) < 60, f"timestamp {ts} ns is not near now")
        got[sub].append(payload)
    eecp, stats, scene = got[7], got[9], got[11]
    # Live rate: at most 50 messages/s per channel (3 s; a margin for the edges).
    check(20 <= len(eecp) <= 3 * 50 + 10, f"{len(eecp)} /eecp messages in 3 s, expected at most 50/s")
    check(len(stats) >= 4, f"{len(stats)} /stats messages in 3 s, expected ~2/s")
    check(all(len(m["scans"]) <= 10 for m in eecp), "a message carries more than scans_per_message scans")
    seqs = [s["seq"] for m in eecp for s in m["scans"]]
    check(seqs == sorted(seqs) and len(set(seqs)) == len(seqs), "/eecp scans out of order or repeated")
    check(all(m["seq"] == m["scans"][-1]["seq"] for m in eecp), "top-level seq is not the batch's newest scan")
    nodes = [n["name"] for n in stats[-1]["nodes"]]
    check(nodes == ["acquire", "filter", "shape", "rbme", "transform", "csv", "view"], f"stats nodes {nodes}")
    ent = scene[-1]["entities"][0]
    # The paper's arm in G (its base link): the base's post P, links l2 and l3,
    # the end effector; a sphere at each joint between them and the EECP's.
    check(ent["frame_id"] == "G" and len(ent["lines"]) == 2 and len(ent["spheres"]) == 4, "scene entity")
    check(len(ent["lines"][0]["points"]) == 3 + 2 * 16, "arm polyline has the base and 16 segments per link")

    # Unsubscribe /eecp: its frames stop (those already queued may still come).
    await ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": [7]}))
    await asyncio.sleep(0.5)
    late = 0
    t0 = time.time()
    while time.time() - t0 < 1.0:
        try:
            m = await asyncio.wait_for(ws.recv(), 0.3)
        except asyncio.TimeoutError:
            continue
        if isinstance(m, bytes) and frame(m)[0] == 7:
            late += 1
    check(late == 0, f"{late} /eecp frames after unsubscribing")

    # Garbage: each answered with a status message, the connection stays.
    for bad, why in [("this is not json", "not JSON"), ("[1,2,3]", "JSON object"), ('{"op": 5}', "JSON object"),
                     ('{"op": "subscribe"}', "subscriptions"),
                     ('{"op":"subscribe","subscriptions":[{"id":1,"channelId":999}]}', "no channel 999"),
                     ('{"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]}', "whole numbers"),
                     ('{"op":"subscribe","subscriptions":[{"id":9,"channelId":1}]}', "in use"),
                     ('{"op":"getParameters","parameterNames":[]}', "not supported"),
                     (b"\x01\x02\x03", "binary")]:
        await ws.send(bad)
        st = await recv_json(ws)
        while st["op"] != "status":
            st = await recv_json(ws)
        check(why in st["message"], f"garbage {bad!r}: status {st['message']!r}, expected to mention {why!r}")
    # An oversized frame closes the connection with 1009 (message too big).
    await ws.send("x" * (100 * 1024))
    try:
        while True:
            await asyncio.wait_for(ws.recv(), 5)
    except websockets.ConnectionClosed as e:
        check(e.code == 1009, f"oversized frame: close code {e.code}, expected 1009")
    # The server is still there for the next client.
    ws2, ch2 = await handshake(run.ws)
    await ws2.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": ch2["/eecp"]["id"]}]}))
    m = await asyncio.wait_for(ws2.recv(), 5)
    while isinstance(m, str):
        m = await asyncio.wait_for(ws2.recv(), 5)
    received = [frame(m)[2]]
    t0 = time.time()
    while time.time() - t0 < 1:
        m = await asyncio.wait_for(ws2.recv(), 5)
        if isinstance(m, bytes):
            received.append(frame(m)[2])
    await ws2.close()
    return eecp + received


async def any_arm(run, q_names):
    """An arm other than the paper's (the planar two-link arm): its own
    channels, and /arm through its joints where its URDF puts them."""
    ws, ch = await handshake(run.ws)
    for topic in ["/eecp", "/tips", "/joints", "/strains", "/arm", "/scene", "/tf", "/stats"]:
        check(topic in ch, f"any arm: channel {topic} not advertised (got {sorted(ch)})")
    props = {t: json.loads(ch[t]["schema"])["properties"] for t in ["/joints", "/tips", "/strains"]}
    check(all(q in props["/joints"] and props["/joints"][q]["description"] == "rad" for q in q_names),
          f"any arm: /joints schema {sorted(props['/joints'])}")
    check("upper_u" in props["/tips"] and props["/tips"]["fore_tz"]["description"] == "rad", "any arm: /tips schema")
    check("upper_s1_g1" in props["/strains"] and "l2_s1_g1" not in props["/strains"], "any arm: /strains schema")
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": ch["/arm"]["id"]}, {"id": 2, "channelId": ch["/tf"]["id"]}]}))
    arms, tfs = [], []
    t0 = time.time()
    while time.time() - t0 < 2.5:
        m = await asyncio.wait_for(ws.recv(), 5)
        if isinstance(m, bytes):
            sub, _, payload = frame(m)
            (arms if sub == 1 else tfs).append(payload)
    await ws.close()
    check(len(arms) >= 20 and tfs, f"any arm: {len(arms)} /arm and {len(tfs)} /tf messages in 2.5 s")
    check(tfs[-1]["child_frame_id"] == "bench" and tfs[-1]["rotation"]["w"] == 1, f"any arm: /tf {tfs[-1]}")
    return arms


def check_any_arm_against_csv(run, arms):
    """Each /arm message against the CSV row of its scan: the EECP where the
    chain put it, and the undeflected joints where the planar arm's URDF
    puts them at the scan's joint values (by hand: the shoulder 0.10 m up
    the bench, the elbow 0.60 m along the upper link, the tool mount 0.45 m
    along the forearm, the EECP 0.05 m past it, both joints about z)."""
    rows = run.rows()
    n = 0
    for a in arms:
        r = rows.get(a["seq"])
        check(r is not None, f"/arm scan {a['seq']} is not in the CSV")
        check(a["frame"] == "bench" and a["up"] == "z", f"/arm frame {a['frame']}, up {a['up']}")
        names = [k["name"] for k in a["links"]]
        check(names == ["bench", "upper", "fore", "tool"], f"/arm links {names}")
        check([len(k["points"]) for k in a["links"]] == [2, 17, 17, 2], "/arm: 16 segments per flexible link")
        for k0, k1 in zip(a["links"], a["links"][1:]):
            check(k0["points"][-1] == k1["points"][0], f"/arm: {k0['name']} does not end where {k1['name']} starts")
        q1, q2 = float(r["shoulder"]), float(r["elbow"])
        c1, s1, c12, s12 = math.cos(q1), math.sin(q1), math.cos(q1 + q2), math.sin(q1 + q2)
        at = [(0, 0, 0.10), (0.60 * c1, 0.60 * s1, 0.10), (0.60 * c1 + 0.45 * c12, 0.60 * s1 + 0.45 * s12, 0.10),
              (0.60 * c1 + 0.50 * c12, 0.60 * s1 + 0.50 * s12, 0.10)]
        got = [k["points"][0] for k in a["links"][1:]] + [a["links"][-1]["points"][-1]]
        deflected = [[float(r[f"p_{j}_{c}"]) for c in "xyz"] for j in ["shoulder", "elbow", "tool_mount"]]
        deflected.append([float(r[c]) for c in "xyz"])
        for j, (p, want, d) in enumerate(zip(got, at, deflected)):
            for c in range(3):
                check(abs(p[c] - want[c]) < 1e-12, f"seq {a['seq']} point {j} axis {c}: {p[c]!r}, by hand {want[c]!r}")
                check(abs(p[c] + p[3 + c] - d[c]) < 1e-12, f"seq {a['seq']} point {j}: not the chain's {d}")
        ee = got[-1]
        for c, k in enumerate(["dx", "dy", "dz"]):
            check(abs(ee[3 + c] - float(r[k])) < 1e-9, f"seq {a['seq']} EECP {k}: /arm {ee[3 + c]}, CSV {r[k]}")
        n += 1
    check(n >= 20, f"only {n} /arm messages compared")
    print(f"any arm: {n} /arm messages through the joints where the URDF puts them, ending at the CSV's EECP")


def check_against_csv(run, messages):
    rows = run.rows()
    n = 0
    for m in messages:
        for s in m["scans"]:
            r = rows.get(s["seq"])
            check(r is not None, f"scan {s['seq']} on /eecp is not in the CSV")
            for k in ["x", "y", "z", "dx", "dy", "dz", "rx", "ry", "rz"]:
                a, b = s[k], float(r[k])
                check(abs(a - b) <= 1e-15 * max(1.0, abs(b)), f"seq {s['seq']} {k}: view {a!r}, CSV {b!r}")
            n += 1
    check(n >= 100, f"only {n} scans compared")
    print(f"protocol: {n} /eecp scans equal the CSV's rows of the same seq")


async def refusals(run):
    # No subprotocol, or another one: HTTP 400, not an upgrade.
    for protos in [None, ["foxglove.sdk.v1"]]:
        try:
            ws = await websockets.connect(run.ws, subprotocols=protos)
            await ws.close()
            fail(f"subprotocols {protos}: the server accepted")
        except websockets.InvalidStatusCode as e:
            check(e.status_code == 400, f"subprotocols {protos}: HTTP {e.status_code}, expected 400")


def http_checks(run):
    st, ty, body = run.http("/")
    check(st == 200 and ty.startswith("text/html") and b"app.js" in body, f"GET /: {st} {ty}")
    for path in ["/app.js", "/vendor/three.module.js", "/vendor/three.core.js", "/vendor/uPlot.esm.js"]:
        st, ty, body = run.http(path)
        check(st == 200 and len(body) > 1000 or path == "/app.js" and st == 200, f"GET {path}: {st}, {len(body)} bytes")
    for path in ["/../../../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/vendor/../../CMakeCache.txt", "/nothing"]:
        st, _, _ = run.http(path)
        check(st == 404, f"GET {path}: {st}, expected 404")
    st, _, _ = run.http("/", method="POST")
    check(st == 405, f"POST /: {st}, expected 405")
    # Garbage and an oversized header on raw sockets: closed, and the server lives on.
    for junk in [b"\x00\xff garbage\r\n\r\n", b"GET / HTTP/1.1\r\nX: " + b"a" * 20000 + b"\r\n\r\n"]:
        s = socket.create_connection(("127.0.0.1", run.port), timeout=5)
        s.sendall(junk)
        try:
            while s.recv(4096):
                pass
        except (ConnectionResetError, socket.timeout):
            pass
        s.close()
    st, _, _ = run.http("/metrics")
    check(st == 200, "the server did not survive garbage")
    print("http: files, 404s for paths outside the page, 405, garbage survived")


def parse_metrics(text):
    out = {}
    for line in text.splitlines():
        if line.startswith("#") or not line:
            continue
        m = re.match(r'^([a-z_]+)(\{[^}]*\})? (\S+)$', line)
        check(m, f"metrics line {line!r}")
        out[(m.group(1), m.group(2) or "")] = float(m.group(3))
    return out


def metrics(run, promtool):
    st, ty, body = run.http("/metrics")
    check(st == 200 and ty.startswith("text/plain; version=0.0.4"), f"/metrics: {st} {ty}")
    p = subprocess.run([promtool, "check", "metrics"], input=body, capture_output=True)
    check(p.returncode == 0, f"promtool check metrics: {p.stdout.decode()} {p.stderr.decode()}")
    # Wait for the end of the run (the view lingers), then the final counters.
    t0 = time.time()
    while True:
        text = run.http("/metrics")[2].decode()
        m = parse_metrics(text)
        if m[("strainflow_run_state", "")] == 2:
            break
        check(time.time() - t0 < 30, "the run did not end")
        time.sleep(0.1)
    stats = run.wait()
    check(stats["outcome"] == "completed", f"outcome {stats['outcome']}")
    n_checked = 0
    for n in stats["nodes"]:
        lab = f'{{node="{n["name"]}",plugin="{n["plugin"]}"}}'
        pairs = [("strainflow_scans_in_total", lab, n["scans_in"]), ("strainflow_scans_out_total", lab, n["scans_out"]),
                 ("strainflow_dropped_scans_total", lab[:-1] + ',reason="queue_full"}', n["dropped_scans"]),
                 ("strainflow_latency_seconds_count", lab, n["latency_ns"]["count"]),
                 ("strainflow_queue_high_water_blocks", lab, n["queue_hwm"]),
                 ("strainflow_queue_capacity_blocks", lab, n["queue_capacity"])]
        if n["kind"] == "sink":
            pairs.append(("strainflow_gap_scans_total", lab, n["gap_scans"]))
        for name, labels, want in pairs:
            got = m.get((name, labels))
            check(got == want, f"{name}{labels}: /metrics {got}, --stats-json {want}")
            n_checked += 1
        # The histogram: cumulative, ending at the count.
        buckets = sorted((float(re.search(r'le="([^"]+)"', k[1]).group(1)), v) for k, v in m.items()
                         if k[0] == "strainflow_latency_seconds_bucket" and k[1].startswith(lab[:-1] + ","))
        check(len(buckets) == 25 and buckets[-1][1] == n["latency_ns"]["count"], f"{n['name']}: histogram buckets")
        check(all(a[1] <= b[1] for a, b in zip(buckets, buckets[1:])), f"{n['name']}: histogram not cumulative")
        # p50 from the JSON lies in the bucket where the count crosses half.
        half = n["latency_ns"]["count"] / 2
        le = next(b[0] for b in buckets if b[1] >= half)
        check(n["latency_ns"]["p50"] * 1e-9 <= le * 1.0000001, f"{n['name']}: p50 above its bucket")
    check(stats["nodes"][0]["scans_out"] == 3000, "the driver did not acquire --scans 3000")
    print(f"metrics: promtool accepts /metrics; {n_checked} final counters equal --stats-json")


async def slow_clients(run):
    # A client that reads nothing: the handshake by hand on a socket with a tiny receive buffer.
    stuck = socket.socket()
    stuck.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    stuck.connect(("127.0.0.1", run.port))
    stuck.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{run.port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   f"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                   f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n").encode())
    answer = b""
    while b"\r\n\r\n" not in answer:
        answer += stuck.recv(1)
    check(answer.startswith(b"HTTP/1.1 101"), f"stuck client's handshake: {answer!r}")
    # It subscribes to everything (ids 1..8, a masked text frame), then never reads again.
    def masked(text):
        data = text.encode()
        head = bytes([0x81, 0x80 | 126]) + struct.pack(">H", len(data)) if len(data) > 125 else bytes([0x81, 0x80 | len(data)])
        return head + b"\0\0\0\0" + data  # a zero mask leaves the payload as it is
    stuck.sendall(masked(json.dumps({"op": "subscribe", "subscriptions": [
        {"id": i, "channelId": i} for i in range(1, 9)]})))
    # A good client beside it, which must keep receiving.
    good, ch = await handshake(run.ws)
    await good.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": ch["/eecp"]["id"]},
                                                                   {"id": 2, "channelId": ch["/stats"]["id"]}]}))
    # 50 clients that connect and go: some mid-handshake, some after subscribing, some abruptly.
    for k in range(50):
        if k % 3 == 0:
            s = socket.create_connection(("127.0.0.1", run.port))
            s.sendall(b"GET / HTTP/1.1\r\nUpgrade: websocket\r\n")
            s.close()
        else:
            ws, c = await handshake(run.ws)
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 3, "channelId": c["/strains"]["id"]}]}))
            if k % 3 == 1:
                await ws.close()
            else:
                ws.transport.abort()
    received, last_stats = 0, None
    t0 = time.time()
    while time.time() - t0 < 10:  # the stuck client never reads, 10 s
        m = await asyncio.wait_for(good.recv(), 5)
        if isinstance(m, bytes):
            sub, _, payload = frame(m)
            received += sub == 1
            if sub == 2:
                last_stats = payload
    check(received >= 10 * 30, f"the good client got {received} /eecp messages in 10 s beside a stuck one")
    m = parse_metrics(run.http("/metrics")[2].decode())
    check(last_stats["view"]["messages_dropped"] > 0,
          f"the stuck client lost nothing: its queue is not bounded? {last_stats['view']} "
          f"{ {k[0]: v for k, v in m.items() if k[0].startswith('strainflow_view')} }")
    check(m[("strainflow_view_messages_dropped_total", '{reason="client_slow"}')] > 0, "drops not in /metrics")
    await good.close()
    # The stuck client reads at last: among what its queue kept, the status
    # telling it how many messages it lost.
    stuck.settimeout(0.5)
    buf, told, t0 = b"", None, time.time()
    while told is None and time.time() - t0 < 8:
        try:
            chunk = stuck.recv(1 << 20)
        except socket.timeout:
            continue
        if not chunk:
            break
        buf += chunk
        while len(buf) >= 2:  # server frames: unmasked
            op, n, at = buf[0] & 0x0F, buf[1] & 0x7F, 2
            if n == 126:
                if len(buf) < 4:
                    break
                n, at = struct.unpack(">H", buf[2:4])[0], 4
            elif n == 127:
                if len(buf) < 10:
                    break
                n, at = struct.unpack(">Q", buf[2:10])[0], 10
            if len(buf) < at + n:
                break
            payload, buf = buf[at:at + n], buf[at + n:]
            if op == 1 and b"strainflow.dropped" in payload:
                told = json.loads(payload)
    check(told is not None and told["level"] == 1 and told["dropped"] > 0,
          f"the stuck client was never told of its drops (last status {told})")
    stuck.close()
    stats = run.wait()
    want = stats["nodes"][0]["scans_out"]
    check(want == 30000, f"the driver acquired {want}, expected --scans 30000")
    for n in stats["nodes"][1:]:
        check(n["scans_in"] == want and n["dropped_scans"] == 0,
              f"{n['name']}: {n['scans_in']} in, {n['dropped_scans']} dropped, with slow clients attached")
    print(f"slow clients: {received} messages to the good client; {last_stats['view']['messages_dropped']} dropped "
          f"for the stuck one, which was told so ({told['message']}); every node took all {want} scans, none dropped")


def raw_request(port, head):
    """One HTTP request by hand; the status line and the body."""
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.sendall(head.encode())
    answer = b""
    try:
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            answer += chunk
            if b"\r\n\r\n" in answer and b"Content-Length" in answer:
                head_end = answer.index(b"\r\n\r\n") + 4
                n = int(re.search(rb"Content-Length: (\d+)", answer).group(1))
                if len(answer) >= head_end + n:
                    break
    finally:
        s.close()
    return answer.split(b"\r\n", 1)[0].decode(), answer.split(b"\r\n\r\n", 1)[-1].decode()


def cpu_seconds(pid):
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def admission(run):
    port = run.port
    upgrade = ("GET / HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n{origin}"
               "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
               f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n")
    # DNS rebinding: a name that resolves here, but is not the view's.
    for req in [f"GET / HTTP/1.1\r\nHost: rebind.example:{port}\r\n\r\n",
                f"GET /stats.json HTTP/1.1\r\nHost: rebind.example:{port}\r\n\r\n",
                upgrade.format(host=f"rebind.example:{port}", origin="")]:
        status, body = raw_request(port, req)
        check(status == "HTTP/1.1 403 Forbidden" and f"Host 'rebind.example:{port}' is not this view's address" in body,
              f"Host rebind.example: {status} {body!r}")
    # A page on another site.
    status, body = raw_request(port, upgrade.format(host=f"127.0.0.1:{port}", origin="Origin: http://evil.example\r\n"))
    check(status == "HTTP/1.1 403 Forbidden" and "Origin 'http://evil.example' is not this view's page" in body,
          f"Origin evil.example: {status} {body!r}")
    # The view's own page, a lab's allowed origin, localhost by name, no Origin (a script): served.
    for origin in [f"http://127.0.0.1:{port}", f"http://localhost:{port}", "https://lab.example"]:
        async with websockets.connect(run.ws, subprotocols=[SUBPROTOCOL], origin=origin) as ws:
            check((await recv_json(ws))["op"] == "serverInfo", f"origin {origin}: no serverInfo")
    status, _ = raw_request(port, f"GET /metrics HTTP/1.1\r\nHost: localhost:{port}\r\nConnection: close\r\n\r\n")
    check(status == "HTTP/1.1 200 OK", f"Host localhost: {status}")
    print("admission: foreign Host (DNS rebinding) and Origin refused with 403; own page, allowed origin served")


def flood(run, n=1000):
    """n idle TCP connections at once, against max_connections 80 and a 1 s
    request timeout: the accept loop must not spin, the run must go on."""
    import resource
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft < n + 64:
        resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, n + 256), hard))
    socks = []
    cpu0, t0 = cpu_seconds(run.p.pid), time.monotonic()
    for _ in range(n):
        s = socket.socket()
        s.setblocking(False)
        try:
            s.connect(("127.0.0.1", run.port))
        except BlockingIOError:
            pass
        socks.append(s)
    time.sleep(2.0)
    busy = (cpu_seconds(run.p.pid) - cpu0) / (time.monotonic() - t0)
    for s in socks:
        s.close()
    check(busy < 0.6, f"strainflow used {busy:.2f} of a core while {n} idle connections were open (a spinning accept?)")
    time.sleep(0.5)
    status, body = raw_request(run.port, f"GET /metrics HTTP/1.1\r\nHost: 127.0.0.1:{run.port}\r\n"
                                         "Connection: close\r\n\r\n")
    check(status == "HTTP/1.1 200 OK", f"/metrics after the flood: {status}")
    refused = float(re.search(r"^strainflow_view_refused_total (\S+)$", body, re.M).group(1))
    open_now = float(re.search(r"^strainflow_view_open_connections (\S+)$", body, re.M).group(1))
    check(refused >= n - 80, f"{refused:.0f} connections refused of {n} against a cap of 80")
    check(open_now <= 80, f"{open_now:.0f} connections open, above max_connections 80")
    stats = run.wait()
    want = stats["nodes"][0]["scans_out"]
    for node in stats["nodes"][1:]:
        check(node["scans_in"] == want and node["dropped_scans"] == 0, f"{node['name']}: scans lost during the flood")
    print(f"flood: {n} idle connections, {busy:.2f} of a core, {refused:.0f} refused at the cap, "
          f"every one of {want} scans through every node")


def descriptor_limit(exe, robot, work):
    """A view whose cap the descriptor limit cannot cover is refused before the run."""
    import resource
    d = os.path.join(work, "nofile")
    os.makedirs(d, exist_ok=True)
    g = os.path.join(d, "g.yaml")
    open(g, "w").write(f"robot: {robot}\nnodes:\n  acquire: {{plugin: sim}}\n"
                       "  view: {plugin: view, input: acquire, port: 0, max_connections: 2000}\n")
    p = subprocess.run([exe, "validate", g], capture_output=True, text=True,
                       preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_NOFILE, (256, 256)))
    check(p.returncode == 2 and "may open 256 descriptors" in p.stderr and "LimitNOFILE=" in p.stderr,
          f"max_connections 2000 under ulimit -n 256: exit {p.returncode}: {p.stderr}")
    print(f"descriptors: {p.stderr.strip()}")


def main():
    scenario, exe, robot, work = sys.argv[1:5]
    if scenario == "protocol":
        run = Run(exe, robot, work, "protocol", args=["--duration", "9"])
        messages = asyncio.run(protocol(run))
        asyncio.run(refusals(run))
        http_checks(run)
        run.wait()
        check_against_csv(run, messages)
    elif scenario == "any_arm":
        planar = os.path.join(os.path.dirname(robot), "planar_two_link.yaml")
        run = Run(exe, planar, work, "any_arm", args=["--duration", "5"], nodes="""  acquire: {plugin: sim_arm, rate_hz: 1000, motion: sine, amplitude: 0.6, frequency: 0.25, payload: 2}
  shape:   {plugin: lagrange, input: acquire}
  rbme:    {plugin: chain, input: shape, variant: exact}
  csv:     {plugin: csv, input: rbme, path: {csv}, extra: [shoulder, elbow, p_shoulder_x, p_shoulder_y, p_shoulder_z,
            p_elbow_x, p_elbow_y, p_elbow_z, p_tool_mount_x, p_tool_mount_y, p_tool_mount_z]}
  view:    {view, input: rbme}
""")
        arms = asyncio.run(any_arm(run, ["shoulder", "elbow"]))
        run.wait()
        check_any_arm_against_csv(run, arms)
    elif scenario == "metrics":
        promtool = shutil.which("promtool") or fail("promtool not found (Debian package prometheus)")
        run = Run(exe, robot, work, "metrics", view="linger_s: 4", args=["--scans", "3000"])
        metrics(run, promtool)
    elif scenario == "slow":
        run = Run(exe, robot, work, "slow", view="client_queue: 16", sim="rate_hz: 2000", args=["--scans", "30000"])
        asyncio.run(slow_clients(run))
    elif scenario == "flood":
        descriptor_limit(exe, robot, work)
        run = Run(exe, robot, work, "flood", args=["--duration", "7"],
                  view="max_clients: 8, max_connections: 80, request_timeout_s: 1, allow_origins: [https://lab.example]")
        asyncio.run(admission(run))
        flood(run)
    else:
        fail(f"unknown scenario {scenario}")


if __name__ == "__main__":
    main()
