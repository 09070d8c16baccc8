"""`plan` latency from Python vs the CLI, and the Python overhead over the Rust call.

    python python/bench/plan_latency.py [MESH] [--runs N] [--cli PATH]

Prints medians over N interleaved runs: the CLI's wall time (process start, load, plan, JSON), the
Python `Object.plan()` wall time (object already loaded), the Rust plan time that report holds
(`timings_ms.total` less load), and the overhead of Python over it.
"""

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

import quadgrasp

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
from conftest import find_cli  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("mesh", nargs="?", default=str(ROOT / "examples" / "meshes" / "cuboctahedron.obj"))
ap.add_argument("--runs", type=int, default=15)
ap.add_argument("--cli", default=find_cli())
a = ap.parse_args()

obj = quadgrasp.load(a.mesh)
obj.plan(backend="cpu")  # warm-up: thread pool, page cache
cli, py, rust = [], [], []
for _ in range(a.runs):
    t = time.perf_counter()
    subprocess.run([a.cli, "plan", a.mesh, "--backend", "cpu", "--json", "/dev/null"], check=True)
    cli.append(time.perf_counter() - t)
    t = time.perf_counter()
    plan = obj.plan(backend="cpu")
    py.append(time.perf_counter() - t)
    tm = plan.timings_ms
    rust.append((tm["total"] - tm["load"] - tm["faces"]) / 1e3)
m = {k: statistics.median(v) * 1e3 for k, v in (("cli", cli), ("py", py), ("rust", rust))}
print(f"{Path(a.mesh).name}: {len(obj)} faces, {a.runs} runs, medians")
print(f"  CLI process (start+load+plan+JSON) {m['cli']:9.1f} ms")
print(f"  Python Object.plan()               {m['py']:9.1f} ms")
print(f"  Rust plan inside it                {m['rust']:9.1f} ms")
print(f"  Python overhead over Rust          {m['py'] - m['rust']:9.2f} ms ({(m['py'] / m['rust'] - 1) * 100:.1f} %)")
