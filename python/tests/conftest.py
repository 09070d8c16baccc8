"""Shared fixtures: the repository's meshes and the `quadgrasp` CLI the results are compared with."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MESHES = ROOT / "examples" / "meshes"
# every bundled mesh but the icospheres of 320 and 1280 faces (minutes to plan; the 80-face one stays)
PLAN_MESHES = sorted(p.name for p in MESHES.iterdir() if p.name not in ("icosphere_2.obj", "icosphere_3.obj"))
# a small, quick folder for batch, shard and Ray runs
BATCH_MESHES = ["tetrahedron.obj", "cube.obj", "octahedron.obj", "triangular_prism.obj", "l_bracket.off"]


def find_cli():
    """The CLI built by cargo: $QUADGRASP_CLI, else the release binary of $CARGO_TARGET_DIR or target/."""
    if os.environ.get("QUADGRASP_CLI"):
        return os.environ["QUADGRASP_CLI"]
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for p in (target / "release" / "quadgrasp", shutil.which("quadgrasp")):
        if p and Path(p).is_file():
            return str(p)
    return None


@pytest.fixture(scope="session")
def cli():
    path = find_cli()
    if path is None:
        pytest.skip("the quadgrasp CLI is not built (cargo build --release, or set QUADGRASP_CLI)")

    def run(*args, check=True):
        r = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"quadgrasp {' '.join(map(str, args))}: {r.stderr}")
        return r

    return run


def strip_timings(d):
    """A report without what differs between two runs of the same plan: its timings."""
    return {k: v for k, v in d.items() if k != "timings_ms"}


def jsonl(path):
    return [strip_timings(json.loads(line)) for line in Path(path).read_text().splitlines()]


@pytest.fixture
def batch_dir(tmp_path):
    """A folder of quick meshes and one broken file (its line is an error line)."""
    d = tmp_path / "meshes"
    d.mkdir()
    for name in BATCH_MESHES:
        shutil.copy(MESHES / name, d / name)
    (d / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    return d
