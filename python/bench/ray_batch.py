"""Wall time of a batch plan: the CLI (`plan DIR --jsonl`) vs `quadgrasp.ray.plan_many` on a local
Ray instance with --cpus CPUs (Ray start-up excluded, reported apart).

    python python/bench/ray_batch.py [--cpus 2] [--runs 3] [--cli PATH]

The folder is the bundled meshes without the 320- and 1280-face icospheres (minutes each).
"""

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import ray

import quadgrasp.ray

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
from conftest import MESHES, PLAN_MESHES, find_cli  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--cpus", type=int, default=2)
ap.add_argument("--runs", type=int, default=3)
ap.add_argument("--cli", default=find_cli())
a = ap.parse_args()

tmp = Path(tempfile.mkdtemp())
d = tmp / "meshes"
d.mkdir()
for name in PLAN_MESHES:
    shutil.copy(MESHES / name, d / name)
t = time.perf_counter()
ray.init(num_cpus=a.cpus, include_dashboard=False, log_to_driver=False)
startup = time.perf_counter() - t
cli, rt = [], []
for i in range(a.runs):
    t = time.perf_counter()
    subprocess.run([a.cli, "plan", str(d), "--jsonl", str(tmp / f"cli{i}.jsonl"), "--backend", "cpu"], check=True,
                   stderr=subprocess.DEVNULL)
    cli.append(time.perf_counter() - t)
    t = time.perf_counter()
    quadgrasp.ray.plan_many([str(d)], out=str(tmp / f"ray{i}.jsonl"), backend="cpu", progress=False)
    rt.append(time.perf_counter() - t)
c, r = statistics.median(cli), statistics.median(rt)
print(f"{len(PLAN_MESHES)} meshes, {a.cpus} CPUs, {a.runs} runs, medians (Ray start-up {startup:.1f} s apart)")
print(f"  CLI batch  {c:7.1f} s\n  Ray batch  {r:7.1f} s  ({r / c:.2f}x the CLI)")
ray.shutdown()
shutil.rmtree(tmp)
