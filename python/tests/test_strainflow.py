# SPDX-License-Identifier: Apache-2.0
"""The Python module against the command line: run() on the same scans as
`strainflow run` gives the same numbers to the last bit; read() of every
format gives the same arrays; bad input raises, naming the cause."""
import csv
import os
import subprocess

import numpy as np
import pytest

import strainflow

CLI = os.environ["STRAINFLOW_CLI"]
ROBOT = os.environ["STRAINFLOW_ROBOT"]
EXAMPLES = os.environ.get("STRAINFLOW_EXAMPLES", "")
EST = ["x", "y", "z", "dx", "dy", "dz", "rx", "ry", "rz",
       "l2_u", "l2_v", "l2_w", "l2_tx", "l2_ty", "l2_tz", "l3_u", "l3_v", "l3_w", "l3_tx", "l3_ty", "l3_tz"]


def cli(*args):
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("sf")
    g = d / "rec.yaml"
    g.write_text(f"robot: {ROBOT}\nnodes:\n"
                 "  acquire: {plugin: sim, rate_hz: max, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5,"
                 " noise: 2e-6}\n"
                 f"  rec: {{plugin: record, input: acquire, path: {d / 'rec.sfrec'}}}\n")
    cli("run", str(g), "--scans", "6000", "--quiet")
    for ext in ["mcap", "h5", "csv"]:
        cli("convert", str(d / "rec.sfrec"), str(d / f"rec.{ext}"))
    # The estimation graph, read from the recording by replay for the CLI.
    est = d / "est.yaml"
    est.write_text(f"robot: {ROBOT}\nblock_size: 256\nnodes:\n"
                   f"  src: {{plugin: replay, path: {d / 'rec.sfrec'}}}\n"
                   "  filter: {plugin: condition, input: src, lowpass_hz: 40, sample_rate_hz: 1000}\n"
                   "  shape: {plugin: lagrange, input: filter}\n"
                   "  rbme: {plugin: chain, input: shape}\n"
                   "  transform: {plugin: global, input: rbme}\n"
                   f"  out: {{plugin: csv, input: transform, path: {d / 'est.csv'}}}\n")
    return d


def cli_estimate(path):
    rows = list(csv.reader(open(path)))
    head = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return head, data


def test_run_equals_the_command_line_to_the_last_bit(work):
    cli("run", str(work / "est.yaml"), "--quiet")
    head, ref = cli_estimate(work / "est.csv")
    out = strainflow.run(str(work / "est.yaml"), strainflow.read(str(work / "rec.sfrec")))
    assert out["stages"] == ["filter", "shape", "rbme", "transform"]
    assert len(out["seq"]) == len(ref) == 6000
    assert np.array_equal(out["seq"], ref[:, head.index("seq")].astype(np.uint64))
    for c in EST:
        got = out["data"][:, out["channels"].index(c)]
        assert np.array_equal(got, ref[:, head.index(c)]), c  # bit for bit, not approximately


def test_run_with_set_equals_the_command_line_with_set(work):
    cli("run", str(work / "est.yaml"), "--quiet", "--set", "nodes.shape.plugin=ko",
        "--set", f"nodes.out.path={work / 'ko.csv'}")
    head, ref = cli_estimate(work / "ko.csv")
    out = strainflow.run(str(work / "est.yaml"), strainflow.read(str(work / "rec.mcap")), set={"nodes.shape.plugin": "ko"})
    for c in EST:
        assert np.array_equal(out["data"][:, out["channels"].index(c)], ref[:, head.index(c)]), c


def test_read_gives_the_same_arrays_from_every_format(work):
    ref = strainflow.read(str(work / "rec.sfrec"))
    assert ref["data"].shape == (6000, len(ref["channels"]))
    assert ref["data"].dtype == np.float64 and ref["seq"].dtype == np.uint64
    assert "l2_s1_g1" in ref["channels"] and len(ref["units"]) == len(ref["channels"])
    assert "unlv" in ref["robot"].lower() or "link" in ref["robot"].lower()
    assert "plugin: sim" in ref["graph"]
    assert ref["gaps"] == [] and ref["truncated"] is None
    for ext in ["mcap", "h5", "csv"]:
        d = strainflow.read(str(work / f"rec.{ext}"))
        assert d["channels"] == ref["channels"], ext
        assert np.array_equal(d["data"], ref["data"]), ext
        assert np.array_equal(d["seq"], ref["seq"]), ext
        if ext != "csv":
            assert np.array_equal(d["t_ns"], ref["t_ns"]), ext
            assert d["graph"] == ref["graph"], ext


def test_plugins_and_their_schemas():
    names = [p.get("name") for p in strainflow.plugins()]
    for n in ["sim", "lagrange", "chain", "global", "view", "mcap"]:
        assert n in names
    lag = strainflow.plugin("condition")
    assert lag["kind"] == "stage" and lag["abi"].startswith("2.")
    p = {q["name"]: q for q in lag["params"]}
    assert "lowpass_hz" in p and p["lowpass_hz"]["unit"] == "Hz"
    with pytest.raises(strainflow.Error, match="did you mean 'lagrange'"):
        strainflow.plugin("lagrnge")


def test_bad_input_raises_naming_the_cause(work):
    with pytest.raises(FileNotFoundError, match="nothing.sfrec"):
        strainflow.read(str(work / "nothing.sfrec"))
    data = (work / "rec.sfrec").read_bytes()
    cut = work / "cut.sfrec"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(strainflow.Error, match="truncated|cut"):
        strainflow.read(str(cut))
    part = strainflow.read(str(cut), allow_truncated=True)
    assert 0 < len(part["seq"]) < 6000 and part["truncated"]
    junk = work / "junk.sfrec"
    junk.write_bytes(b"not a recording at all")
    with pytest.raises(strainflow.Error, match="junk.sfrec"):
        strainflow.read(str(junk))
    scans = strainflow.read(str(work / "rec.csv"))
    typo = work / "typo.yaml"
    typo.write_text((work / "est.yaml").read_text().replace("lowpass_hz", "lowpas_hz"))
    with pytest.raises(strainflow.Error, match=r"typo.yaml:\d+:\d+: nodes.filter.lowpas_hz.*did you mean 'lowpass_hz'"):
        strainflow.run(str(typo), scans)
    with pytest.raises(TypeError, match="float64"):
        strainflow.run(str(work / "est.yaml"), {"channels": scans["channels"], "data": scans["data"].astype(np.int64)})
    with pytest.raises(ValueError, match="expected shape"):
        strainflow.run(str(work / "est.yaml"), {"channels": scans["channels"], "data": scans["data"][:, :5]})
    with pytest.raises(ValueError, match="needs 'data'"):
        strainflow.run(str(work / "est.yaml"), {"channels": scans["channels"]})
    missing = {"channels": scans["channels"][1:], "data": np.ascontiguousarray(scans["data"][:, 1:])}
    with pytest.raises(strainflow.Error):
        strainflow.run(str(work / "est.yaml"), {"channels": ["t"], "data": np.zeros((3, 1))})
    with pytest.raises(FileNotFoundError):
        strainflow.run(str(work / "none.yaml"), missing)


def test_every_function_has_a_docstring():
    for f in [strainflow.read, strainflow.run, strainflow.plugins, strainflow.plugin]:
        assert f.__doc__ and len(f.__doc__) > 40


def test_the_example_runs_headless(work):
    script = os.path.join(EXAMPLES, "analyse_recording.py")
    png = work / "example.png"
    p = subprocess.run(["/usr/bin/python3", script, str(work / "rec.mcap"), str(work / "est.yaml"), str(png)],
                       capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stderr
    assert "ko" in p.stdout and png.stat().st_size > 20000
