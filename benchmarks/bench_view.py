#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""View benchmark: throughput.yaml (the sim as fast as it goes through every
stage) without a view, and with a view sink and 3 clients subscribed to
every channel, interleaved in one session; medians of the driver's scans/s
(from --stats-json) and their ratio.

    /usr/bin/python3 benchmarks/bench_view.py [build/bin/strainflow] [--pairs 5] [--seconds 4]
"""
import argparse
import asyncio
import json
import os
import statistics
import subprocess
import tempfile

import websockets

HERE = os.path.dirname(os.path.abspath(__file__))
CLIENTS = 3
GRAPH = os.path.join(HERE, "..", "pipeline_configs", "throughput.yaml")


def run(exe, seconds, view, work):
    stats = os.path.join(work, "stats.json")
    args = [exe, "run", GRAPH, "--quiet", "--duration", str(seconds), "--stats-json", stats]
    url_file = os.path.join(work, "url")
    if os.path.exists(url_file):
        os.remove(url_file)
    if view:
        args += ["--set", f"nodes.view={{plugin: view, input: transform, port: 0, url_file: {url_file}}}"]
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    received = [0]

    async def client(ws_url):
        async with websockets.connect(ws_url, subprotocols=["foxglove.websocket.v1"], max_size=2**24) as ws:
            await ws.recv()
            adv = json.loads(await ws.recv())
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": c["id"], "channelId": c["id"]} for c in adv["channels"]]}))
            try:
                while True:
                    await ws.recv()
                    received[0] += 1
            except websockets.ConnectionClosed:
                pass

    async def clients():
        while not (os.path.exists(url_file) and open(url_file).read().endswith("\n")):
            await asyncio.sleep(0.02)
        port = open(url_file).read().strip().rsplit(":", 1)[1].strip("/")
        await asyncio.gather(*[client(f"ws://127.0.0.1:{port}/") for _ in range(CLIENTS)])
        if not CLIENTS:
            await asyncio.get_running_loop().run_in_executor(None, p.wait)

    if view:
        asyncio.run(clients())
    p.wait()
    s = json.load(open(stats))
    return s["nodes"][0]["scans_out"] / s["elapsed_s"], received[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("exe", nargs="?", default=os.path.join(HERE, "..", "build", "bin", "strainflow"))
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=4)
    ap.add_argument("--clients", type=int, default=3)
    a = ap.parse_args()
    global CLIENTS
    CLIENTS = a.clients
    base, view, msgs = [], [], []
    with tempfile.TemporaryDirectory() as work:
        for k in range(a.pairs):
            b, _ = run(a.exe, a.seconds, False, work)
            v, m = run(a.exe, a.seconds, True, work)
            base.append(b)
            view.append(v)
            msgs.append(m / a.seconds)
            print(f"pair {k + 1}: without view {b:,.0f} scans/s, with view + {CLIENTS} clients {v:,.0f} scans/s "
                  f"({m / a.seconds:,.0f} messages/s to the clients)", flush=True)
    mb, mv = statistics.median(base), statistics.median(view)
    print(f"median without view {mb:,.0f} scans/s; with view and {CLIENTS} clients {mv:,.0f} scans/s; "
          f"ratio {mv / mb:.3f} (target >= 0.95); {statistics.median(msgs):,.0f} messages/s delivered")


if __name__ == "__main__":
    main()
