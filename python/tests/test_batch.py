"""Batch lines, shards and the Ray batch against the CLI's `plan --jsonl`."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import quadgrasp
from quadgrasp import _native
from conftest import jsonl

OPTIONS = dict(mu=0.36, top=10, com=None, position="exact", contacts="optimized", backend="cpu", inset=0.05)


def cli_batch(cli, command, d, out, *extra):
    cli(command, d, "--jsonl", out, "--backend", "cpu", *extra)
    return jsonl(out)


def test_plan_record_equals_cli_line(cli, batch_dir, tmp_path):
    expected = cli_batch(cli, "plan", batch_dir, tmp_path / "cli.jsonl")
    keys = _native.expand_inputs([str(batch_dir)])
    got = [strip(json.loads(_native.plan_record(k, k, None, **OPTIONS))) for k in keys]
    assert got == expected
    assert [line["ok"] for line in got].count(False) == 1  # broken.obj, recorded and skipped over


def strip(d):
    return {k: v for k, v in d.items() if k != "timings_ms"}


@pytest.mark.parametrize("command", ["plan", "screen"])
def test_shards_union_equals_the_whole(cli, batch_dir, tmp_path, command):
    whole = cli_batch(cli, command, batch_dir, tmp_path / "whole.jsonl")
    parts = [cli_batch(cli, command, batch_dir, tmp_path / f"part{i}.jsonl", "--shard", f"{i}/3") for i in range(3)]
    keys = [[line["mesh"] for line in p] for p in parts]
    assert sum(map(len, keys)) == len(whole) and len(set().union(*map(set, keys))) == len(whole)
    as_set = lambda lines: sorted(json.dumps(x, sort_keys=True) for x in lines)
    assert as_set([x for p in parts for x in p]) == as_set(whole)
    # each shard keeps the input order, and the Python side agrees on membership
    order = [line["mesh"] for line in whole]
    for i, k in enumerate(keys):
        assert k == [m for m in order if m in k]
        assert all(_native.shard_contains(m, f"{i}/3") == (m in k) for m in order)


def test_shard_usage_errors(cli, batch_dir, tmp_path):
    for args in (["plan", batch_dir / "cube.obj", "--shard", "0/2"], ["screen", batch_dir, "--jsonl", tmp_path / "o", "--shard", "2/2"]):
        r = cli(*args, check=False)
        assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr


ray = pytest.importorskip("ray")
import quadgrasp.ray  # noqa: E402  (after the skip: it needs ray only when called)


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray.get_runtime_context().gcs_address
    ray.shutdown()


def test_ray_batch_equals_cli_batch(cli, local_ray, batch_dir, tmp_path):
    expected = cli_batch(cli, "plan", batch_dir, tmp_path / "cli.jsonl")
    out = tmp_path / "ray.jsonl"
    summary = quadgrasp.ray.plan_many([str(batch_dir)], out=str(out), backend="cpu", progress=False)
    assert summary == {"planned": len(expected) - 1, "failed": 1, "skipped": 0}
    assert jsonl(out) == expected
    # resumed: nothing left to do, nothing written
    before = out.read_bytes()
    assert quadgrasp.ray.plan_many([str(batch_dir)], out=str(out), backend="cpu", progress=False)["skipped"] == len(expected)
    assert out.read_bytes() == before


def test_ray_objects_and_bad_options(local_ray, tmp_path):
    cube = quadgrasp.load(Path(__file__).resolve().parents[2] / "examples" / "meshes" / "cube.obj")
    out = tmp_path / "objects.jsonl"
    quadgrasp.ray.plan_many([cube], out=str(out), backend="cpu", progress=False)
    (line,) = jsonl(out)
    assert line["mesh"] == "cube.obj" and line["ok"] and line["counts"] == cube.plan(backend="cpu").to_dict()["counts"]
    with pytest.raises(TypeError, match="unknown plan options"):
        quadgrasp.ray.plan_many([cube], out=str(out), nu=1)
    with pytest.raises(ValueError, match="unknown position mode"):
        quadgrasp.ray.plan_many([cube], out=str(out), position="x")
    with pytest.raises(ValueError, match="two objects are named"):
        quadgrasp.ray.plan_many([cube, cube], out=str(out))


def test_killed_ray_batch_loses_and_duplicates_nothing(cli, local_ray, batch_dir, tmp_path):
    expected = cli_batch(cli, "plan", batch_dir, tmp_path / "cli.jsonl")
    out = tmp_path / "killed.jsonl"
    code = (
        "import quadgrasp.ray\n"
        f"quadgrasp.ray.plan_many([{str(batch_dir)!r}], out={str(out)!r}, address={local_ray!r}, backend='cpu', progress=False)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not (out.exists() and out.read_bytes().count(b"\n") >= 1):
            time.sleep(0.05)
        os.killpg(p.pid, signal.SIGKILL)
    finally:
        p.wait()
    written = out.read_bytes().count(b"\n")
    assert 1 <= written <= len(expected)
    with open(out, "ab") as f:
        f.write(b'{"schema": "quadgrasp.plan/1", "mesh": "torn')  # a line cut by a kill mid-write
    quadgrasp.ray.plan_many([str(batch_dir)], out=str(out), backend="cpu", progress=False)
    assert jsonl(out) == expected


def test_ray_many_grasps_write_lines_and_arrays(cli, local_ray, batch_dir, tmp_path):
    """`plan_many(..., grasps=K, npz=DIR)`: each line is `plan --grasps K --jsonl`'s, and each planned
    object's arrays are in DIR, equal to the line's grasps."""
    (batch_dir / "broken.obj").unlink()
    want = tmp_path / "cli.jsonl"
    cli("plan", batch_dir, "--grasps", 6, "--backend", "cpu", "--jsonl", want)
    out, arrays = tmp_path / "ray.jsonl", tmp_path / "npz"
    summary = quadgrasp.ray.plan_many(
        [str(batch_dir)], out=str(out), backend="cpu", progress=False, grasps=6, npz=str(arrays)
    )
    assert summary["failed"] == 0
    lines = jsonl(out)
    assert lines == jsonl(want)
    for line in lines:
        a = np.load(arrays / quadgrasp.ray.npz_name(line["mesh"]))
        k = len(line["grasps"])
        assert 1 <= k <= 6 and line["distinct"]["emitted"] == k
        assert a["points"].shape == (k, 4, 3) and a["normals"].shape == (k, 4, 3) and a["forces"].shape == (k, 4, 3)
        assert a["metric_epsilon_l1_m4"].shape == (k,)
        assert np.array_equal(a["points"][0], [c["point"] for c in line["grasps"][0]["contacts"]])
        assert np.all(np.diff(a["metric_epsilon_l1_m4"]) <= 0)  # most robust first
