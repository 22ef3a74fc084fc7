# SPDX-License-Identifier: Apache-2.0
"""Hostile recordings and arrays, through the command line and the module:
crafted HDF5 files (made with h5py, an independent writer), MCAP files
damaged or written by hand from the specification, and wrong numpy arrays.
Each is refused naming the cause (convert: exit 1, strainflow.read and
strainflow.run: an exception), never a crash, never data read silently
from elsewhere, never scans lost without a word."""
import os
import signal
import struct
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import strainflow

CLI = os.environ["STRAINFLOW_CLI"]
ROBOT = os.environ["STRAINFLOW_ROBOT"]
TEST_PLUGINS = os.environ.get("STRAINFLOW_TEST_PLUGIN_DIR", "")


def cli(*args):
    return subprocess.run([CLI, *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def rec(tmp_path_factory):
    """A sim recording of 6000 scans, and its .h5 and .mcap copies."""
    d = tmp_path_factory.mktemp("hostile")
    g = d / "rec.yaml"
    g.write_text(f"robot: {ROBOT}\nnodes:\n"
                 "  acquire: {plugin: sim, rate_hz: max, motion: sine, payload: 5, noise: 2e-6}\n"
                 f"  rec: {{plugin: record, input: acquire, path: {d / 'rec.sfrec'}}}\n")
    assert cli("run", str(g), "--scans", "6000", "--quiet").returncode == 0
    for ext in ["h5", "mcap", "csv"]:
        p = cli("convert", str(d / "rec.sfrec"), str(d / f"rec.{ext}"))
        assert p.returncode == 0, p.stderr
    return d


def refused(path, phrase, out):
    """convert and strainflow.read both refuse `path`, naming `phrase`."""
    p = cli("convert", str(path), str(out))
    assert p.returncode == 1, f"{path.name}: exit {p.returncode}: {p.stderr}"
    assert phrase in p.stderr, f"{path.name}: {p.stderr}"
    assert not out.exists()
    with pytest.raises(strainflow.Error, match=phrase.replace("(", r"\(").replace(")", r"\)")):
        strainflow.read(str(path))


# ---- HDF5 ---------------------------------------------------------------------

def craft_h5(rec, name, edit):
    """A copy of the product's .h5 with `edit(f)` applied by h5py."""
    path = rec / name
    path.write_bytes((rec / "rec.h5").read_bytes())
    with h5py.File(path, "r+") as f:
        edit(f)
    return path


def replace(f, name, data, **kw):
    attrs = dict(f[name].attrs)
    del f[name]
    d = f.create_dataset(name, data=data, **kw)
    for k, v in attrs.items():
        d.attrs[k] = v


def test_h5_rank_three_is_refused_not_a_stack_overflow(rec):
    n = len(h5py.File(rec / "rec.h5")["sequence"])
    path = craft_h5(rec, "rank3.h5", lambda f: replace(f, "sequence", np.zeros((n, 2, 2), np.uint64)))
    refused(path, "/sequence has 3 dimensions, not 1", rec / "o.csv")
    path = craft_h5(rec, "rank3s.h5", lambda f: replace(f, "strains", np.zeros((n, 2, 2))))
    refused(path, "/strains has 3 dimensions, not 2", rec / "o.csv")


def test_h5_that_reads_other_files_is_refused(rec):
    secret = rec / "secret.bin"
    secret.write_bytes(struct.pack("<6000Q", *range(7, 6007)))
    n = 6000

    def external(f):
        del f["sequence"]
        f.create_dataset("sequence", shape=(n,), dtype=np.uint64, external=[(str(secret), 0, n * 8)])

    refused(craft_h5(rec, "external.h5", external), "/sequence keeps its data in external files", rec / "o.csv")

    other = rec / "other.h5"
    with h5py.File(other, "w") as o:
        o["seq"] = np.arange(7, 7 + n, dtype=np.uint64)

    def link(f):
        del f["sequence"]
        f["sequence"] = h5py.ExternalLink(str(other), "/seq")

    refused(craft_h5(rec, "elink.h5", link), "/sequence is an external link", rec / "o.csv")

    def virtual(f):
        del f["sequence"]
        layout = h5py.VirtualLayout(shape=(n,), dtype=np.uint64)
        layout[:] = h5py.VirtualSource(str(other), "seq", shape=(n,))
        f.create_virtual_dataset("sequence", layout)

    refused(craft_h5(rec, "virtual.h5", virtual), "/sequence is a virtual dataset", rec / "o.csv")


def test_h5_claiming_more_than_it_holds_is_refused_at_once(rec):
    def huge(f):
        for name in ["sequence", "acquisition_time_ns", "flags"]:
            dt = f[name].dtype
            del f[name]
            f.create_dataset(name, shape=(2 ** 40,), dtype=dt, chunks=(4096,))

    path = craft_h5(rec, "huge.h5", huge)
    h5py.File(path, "r").close()
    t0 = time.monotonic()
    refused(path, "claims 1099511627776 values", rec / "o.csv")
    assert time.monotonic() - t0 < 30


@pytest.mark.parametrize("name,data,phrase", [
    ("sequence", [0.0, float("nan")], "/sequence rows 0..4095: a value that is not a whole number"),
    ("sequence", [0.0, 1.5], "/sequence rows 0..4095: a value that is not a whole number"),
    ("sequence", [0, -1], "/sequence rows 0..4095: a value below the type's range"),
    ("acquisition_time_ns", [0, 2 ** 63], "/acquisition_time_ns rows 0..4095: a value above the type's range"),
    ("flags", [0, 2 ** 40], "/flags rows 0..4095: a value above the type's range"),
])
def test_h5_values_out_of_range_are_refused_not_clamped(rec, name, data, phrase):
    def edit(f):
        old = f[name][:]
        dtype = np.float64 if isinstance(data[1], float) else (np.uint64 if data[1] >= 2 ** 63 else np.int64)
        new = old.astype(dtype)
        new[: len(data)] = data
        replace(f, name, new)

    refused(craft_h5(rec, f"bad_{name}_{abs(hash(str(data)))}.h5", edit), phrase, rec / "o.csv")


def test_h5_filter_it_does_not_read_is_refused(rec):
    path = craft_h5(rec, "lzf.h5", lambda f: replace(f, "flags", f["flags"][:], compression="lzf"))
    refused(path, "uses HDF5 filter 32000", rec / "o.csv")


def test_h5_that_crashes_libhdf5_is_refused_not_a_crash(rec):
    """A file fuzzing found (fuzz/corpus/hdf5): libhdf5 1.10 copies 2^60
    bytes from its global heap reading an attribute. The library runs in
    the reader's child process, so the reader refuses the file instead."""
    corpus = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(ROBOT))), "fuzz", "corpus", "hdf5")
    path = rec / "segv.h5"
    path.write_bytes(open(os.path.join(corpus, "libhdf5_segv_global_heap.h5"), "rb").read())
    refused(path, "the HDF5 library was killed by signal", rec / "o.csv")


def test_h5_whole_file_still_reads(rec):
    a = strainflow.read(str(rec / "rec.h5"))
    b = strainflow.read(str(rec / "rec.sfrec"))
    assert np.array_equal(a["seq"], b["seq"]) and np.array_equal(a["data"], b["data"], equal_nan=True)


# ---- MCAP ---------------------------------------------------------------------

def records(data):
    """(offset, opcode, length) of each top-level record after the magic."""
    at, out = 8, []
    while at + 9 <= len(data):
        op, n = struct.unpack_from("<BQ", data, at)
        out.append((at, op, n))
        if op == 0x02:
            break
        at += 9 + n
    return out


def test_mcap_chunk_length_flip_in_a_finished_file_is_damage(rec):
    data = bytearray((rec / "rec.mcap").read_bytes())
    chunks = [r for r in records(data) if r[1] == 0x06]
    assert len(chunks) >= 3, "the file needs chunks before and after the damaged one"
    at = chunks[1][0]
    data[at + 1 + 5] ^= 0x01  # bit 40 of the second chunk's length: past the end of the file
    bad = rec / "chunklen.mcap"
    bad.write_bytes(bytes(data))
    p = cli("convert", str(bad), str(rec / "o.csv"))
    assert p.returncode == 1, p.stderr
    assert "damaged, not cut" in p.stderr and "--salvage" in p.stderr, p.stderr
    assert not (rec / "o.csv").exists()
    with pytest.raises(strainflow.Error, match="damaged, not cut"):
        strainflow.read(str(bad))
    # --salvage reads on at the next chunk the summary indexes, and says what was lost.
    p = cli("convert", "--salvage", str(bad), str(rec / "s.csv"))
    assert p.returncode == 0, p.stderr
    assert "skipped to the next chunk" in p.stderr and "lost" in p.stderr, p.stderr
    got = strainflow.read(str(bad), salvage=True)
    full = strainflow.read(str(rec / "rec.mcap"))
    assert 0 < len(got["seq"]) < len(full["seq"])
    assert got["damage"] and "sequence numbers" in got["damage"][0]
    lost = set(full["seq"].tolist()) - set(got["seq"].tolist())
    first, last = min(lost), max(lost)
    assert f"sequence numbers {first}..{last} lost" in got["damage"][0], got["damage"]
    kept = np.isin(full["seq"], got["seq"])
    assert np.array_equal(full["data"][kept], got["data"], equal_nan=True)


def test_mcap_chunk_that_vanishes_is_counted_against_the_summary(rec):
    data = bytearray((rec / "rec.mcap").read_bytes())
    chunks = [r for r in records(data) if r[1] == 0x06]
    data[chunks[1][0]] = 0x07  # the chunk's opcode flipped to a Message Index: skipped, before
    bad = rec / "chunkop.mcap"
    bad.write_bytes(bytes(data))
    refused(bad, "its summary counts", rec / "o.csv")


def mcap_by_hand(messages, channels_after=()):
    """A small MCAP written here from the specification (no chunks): the
    strainflow header metadata with channels x, schema 1, channel 1 /scans,
    then `messages` (JSON texts) on channel 1, then `channels_after` channel
    records, then Data End and the footer."""
    def s(v):
        b = v.encode()
        return struct.pack("<I", len(b)) + b

    def rec_(op, body):
        return struct.pack("<BQ", op, len(body)) + body

    def smap(m):
        body = b"".join(s(k) + s(v) for k, v in m)
        return struct.pack("<I", len(body)) + body

    def channel(cid, topic):
        return rec_(0x04, struct.pack("<HH", cid, 1) + s(topic) + s("json") + smap([]))

    out = b"\x89MCAP0\r\n" + rec_(0x01, s("") + s("hand"))
    out += rec_(0x0C, s("strainflow") + smap([("format", "1"), ("channels", "x"), ("units", "m")]))
    out += rec_(0x03, struct.pack("<H", 1) + s("strainflow.ScanBlock") + s("jsonschema") + s("{}"))
    out += channel(1, "/scans")
    for i, m in enumerate(messages):
        out += rec_(0x05, struct.pack("<HIQQ", 1, i, 1000 + i, 1000 + i) + m.encode())
        for cid, topic in channels_after if i == 0 else ():
            out += channel(cid, topic)
    out += rec_(0x0F, struct.pack("<I", 0))
    out += rec_(0x02, struct.pack("<QQI", 0, 0, 0)) + b"\x89MCAP0\r\n"
    return out


def block(seq, t_ns, flags, x):
    return ('{"n":%d,"seq":[%s],"t_ns":[%s],"flags":[%s],"values":{"x":[%s]}}'
            % (len(x), ",".join(seq), ",".join(t_ns), ",".join(flags), ",".join(x)))


def test_mcap_by_hand_reads(rec):
    good = rec / "hand.mcap"
    good.write_bytes(mcap_by_hand([block(["0", "1"], ["10", "20"], ["0", "4"], ["0.5", "1.5"]),
                                   block(["2"], ["30"], ["0"], ["2.5"])]))
    d = strainflow.read(str(good))
    assert d["seq"].tolist() == [0, 1, 2] and d["flags"].tolist() == [0, 4, 0]
    assert d["data"][:, 0].tolist() == [0.5, 1.5, 2.5]


def test_mcap_channel_redefined_mid_file_is_refused(rec):
    bad = rec / "redefined.mcap"
    bad.write_bytes(mcap_by_hand([block(["0"], ["10"], ["0"], ["0.5"]), block(["1"], ["20"], ["0"], ["1.5"])],
                                 channels_after=[(1, "/other")]))
    refused(bad, "channel 1 defined again, differently", rec / "o.csv")


@pytest.mark.parametrize("field,values,phrase", [
    ("seq", ["-1"], "seq -1 is not a whole number >= 0"),
    ("seq", ["1.5"], "seq 1.5 is not a whole number >= 0"),
    ("t_ns", ["9223372036854775808"], "t_ns 9223372036854775808 is not a whole number in int64's range"),
    ("t_ns", ["2.5"], "t_ns 2.5 is not a whole number"),
    ("flags", ["4294967296"], "flags 4294967296 is not a whole number in uint32's range"),
    ("flags", ["-1"], "flags -1 is not"),
])
def test_mcap_numbers_out_of_range_are_refused(rec, field, values, phrase):
    f = {"seq": ["0"], "t_ns": ["10"], "flags": ["0"]}
    f[field] = values
    bad = rec / f"num_{field}_{values[0].replace('.', '_').replace('-', 'm')}.mcap"
    bad.write_bytes(mcap_by_hand([block(f["seq"], f["t_ns"], f["flags"], ["0.5"])]))
    refused(bad, phrase, rec / "o.csv")


def test_mcap_every_single_bit_flip_is_refused_or_harmless(rec):
    """One bit flipped in each byte (the bit rotating with the offset) of a
    small finished file: the reader either refuses it or reads every scan
    as they are; never fewer scans without an error."""
    g = rec / "small.yaml"
    g.write_text(f"robot: {ROBOT}\nblock_size: 16\nnodes:\n"
                 "  acquire: {plugin: sim, rate_hz: max}\n"
                 f"  rec: {{plugin: mcap, input: acquire, path: {rec / 'small.mcap'}, chunk_kib: 4}}\n")
    p = cli("run", str(g), "--scans", "48", "--quiet")
    assert p.returncode == 0, p.stderr
    base = (rec / "small.mcap").read_bytes()
    ref = strainflow.read(str(rec / "small.mcap"))
    assert len(ref["seq"]) == 48
    flipped = rec / "flip.mcap"
    refused_n = harmless = 0
    for i in range(len(base)):
        data = bytearray(base)
        data[i] ^= 1 << (i % 8)
        flipped.write_bytes(bytes(data))
        try:
            d = strainflow.read(str(flipped))
        except strainflow.Error:
            refused_n += 1
            continue
        assert d["seq"].tolist() == ref["seq"].tolist(), f"byte {i}: {len(d['seq'])} scans, no error"
        assert np.array_equal(d["data"], ref["data"], equal_nan=True), f"byte {i}: values changed, no error"
        assert d["truncated"] is None, f"byte {i}: read as a cut: {d['truncated']}"
        harmless += 1
    print(f"{len(base)} flips: {refused_n} refused, {harmless} harmless")
    assert refused_n > 0 and harmless > 0


# ---- arrays into strainflow.run -------------------------------------------------

@pytest.fixture(scope="module")
def est(rec):
    g = rec / "est.yaml"
    g.write_text(f"robot: {ROBOT}\nnodes:\n"
                 f"  src: {{plugin: replay, path: {rec / 'rec.sfrec'}}}\n"
                 "  shape: {plugin: lagrange, input: src}\n")
    return str(g), strainflow.read(str(rec / "rec.sfrec"))


@pytest.mark.parametrize("key,value,error,phrase", [
    ("seq", lambda n: ["a"] * n, TypeError, r"scans\['seq'\]: expected whole numbers"),
    ("t_ns", lambda n: [None] * n, TypeError, r"scans\['t_ns'\]: expected whole numbers"),
    ("seq", lambda n: np.full(n, np.nan), ValueError, r"scans\['seq'\]\[0\] = nan: not a whole number"),
    ("seq", lambda n: np.arange(n) - 1, ValueError, r"scans\['seq'\]\[0\] = -1: not a whole number"),
    ("seq", lambda n: np.arange(n) + 0.5, ValueError, r"scans\['seq'\]\[0\] = 0.5"),
    ("t_ns", lambda n: np.full(n, 2 ** 63, np.uint64), ValueError, r"scans\['t_ns'\]\[0\] = 9223372036854775808"),
    ("seq", lambda n: np.arange(n + 1), ValueError, r"expected \d+ values, one per scan"),
    ("channels", lambda n: [1] * 56, TypeError, r"scans\['channels'\]: expected a list of channel names"),
])
def test_run_refuses_wrong_arrays_naming_them(est, key, value, error, phrase):
    graph, scans = est
    n = len(scans["seq"])
    bad = {"channels": scans["channels"], "data": scans["data"], key: value(n)}
    if key == "channels":
        bad["channels"] = value(n)[: len(scans["channels"])]
    with pytest.raises(error, match=phrase):
        strainflow.run(graph, bad)


def test_run_reads_zero_stride_views_as_their_values(est):
    graph, scans = est
    n = len(scans["seq"])
    row = scans["data"][100]
    view = {"channels": scans["channels"], "data": np.broadcast_to(row, (n, len(row))),
            "seq": np.broadcast_to(np.uint64(5), (n,)), "t_ns": np.broadcast_to(np.int64(7), (n,))}
    dense = {"channels": scans["channels"], "data": np.tile(row, (n, 1)), "seq": np.full(n, 5, np.uint64),
             "t_ns": np.full(n, 7, np.int64)}
    a, b = strainflow.run(graph, view), strainflow.run(graph, dense)
    assert np.array_equal(a["data"], b["data"], equal_nan=True) and a["seq"].tolist() == [5] * n


@pytest.mark.skipif(not TEST_PLUGINS, reason="needs the test plugins (STRAINFLOW_TEST_PLUGIN_DIR)")
def test_ctrl_c_interrupts_run_within_a_fraction_of_a_second(tmp_path):
    # A stage that spends 100 us a scan: 100000 scans take 10 s.
    g = tmp_path / "slow.yaml"
    g.write_text(f"robot: {ROBOT}\nplugin_path: {TEST_PLUGINS}\nnodes:\n"
                 "  src: {plugin: tcounter}\n  slow: {plugin: tgood, input: src, work_ns: [100000]}\n")
    script = textwrap.dedent(f"""
        import sys, time, numpy as np, strainflow
        scans = {{"channels": ["x"], "data": np.zeros((100000, 1))}}
        print("start", flush=True)
        t0 = time.monotonic()
        try:
            strainflow.run({str(g)!r}, scans)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", time.monotonic(), flush=True)
            sys.exit(3)
    """)
    env = dict(os.environ)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == "start"
    time.sleep(1.0)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 3, out
    took = float(out.split()[1]) - sent
    print(f"KeyboardInterrupt {took * 1000:.0f} ms after SIGINT")
    assert took < 2.0, f"{took:.2f} s after SIGINT (the run itself takes 10 s)"
