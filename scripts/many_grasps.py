#!/usr/bin/env python3
"""Benchmark `plan --grasps K` on the first COUNT pybullet random objects (pybullet_data/random_urdfs,
unpacked by scripts/real_objects.sh into ~/.cache/quadgrasp-real).

    python3 scripts/many_grasps.py [--count 100] [--grasps 100] [--oracle-every 10] [--bin PATH]

Per object: faces, face sets taken from the search, grasps emitted, the least distance between two of
them (as a fraction of the bounding-box diagonal), wall time of the `plan` process; then the totals and
verified grasps per second overall. Every --oracle-every-th plan is checked by the independent oracle
(`verify.py --strict`, when ../shared/oracle or $QUADGRASP_ORACLE has it). Prints a Markdown table.
"""
import argparse, glob, json, os, subprocess, sys, tempfile, time
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("--count", type=int, default=100)
ap.add_argument("--grasps", type=int, default=100)
ap.add_argument("--oracle-every", type=int, default=10)
ap.add_argument("--cache", default=os.path.expanduser("~/.cache/quadgrasp-real"))
ap.add_argument("--bin", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", "target"), "release", "quadgrasp"))
ap.add_argument("--extra", default="", help="more plan flags, e.g. '--finger-radius 0.002'")
a = ap.parse_args()
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
oracle = os.environ.get("QUADGRASP_ORACLE", os.path.join(root, "..", "shared", "oracle"))
verify = os.path.join(oracle, "verify.py")
meshes = sorted(glob.glob(os.path.join(a.cache, "pybullet_data", "random_urdfs", "*", "*.obj")))[: a.count]
if not meshes:
    sys.exit("no pybullet random objects: run scripts/real_objects.sh 1 first (it unpacks them)")
out = tempfile.mkdtemp()
rows, total_grasps, total_wall, checked, failed = [], 0, 0.0, 0, 0
print(f"| object | faces | sets | grasps | least distance / diag | plan s | oracle |\n|---|---|---|---|---|---|---|")
for i, mesh in enumerate(meshes):
    name = os.path.basename(mesh)
    plan = os.path.join(out, name + ".json")
    t = time.perf_counter()
    r = subprocess.run([a.bin, "plan", mesh, "--grasps", str(a.grasps), "--backend", "cpu", "--json", plan, *a.extra.split()],
                       capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        print(f"| {name} | - | - | error | - | {wall:.2f} | {r.stderr.strip()[:60]} |")
        continue
    d = json.load(open(plan))
    v = np.array([p for f in d["faces"] for p in f["vertices"]])
    diag = float(np.linalg.norm(v.max(0) - v.min(0))) if len(v) else float("nan")
    s = d.get("distinct") or {}
    k = len(d["grasps"])
    least = s.get("least_distance")
    verdict = "-"
    if a.oracle_every and i % a.oracle_every == 0 and os.path.isfile(verify) and k:
        o = subprocess.run([sys.executable, verify, mesh, plan, "--strict"], capture_output=True, text=True)
        checked += 1
        verdict = "passes" if o.returncode == 0 else "FAILS"
        failed += o.returncode != 0
    total_grasps += k
    total_wall += wall
    rows.append((k, wall, least / diag if least is not None else None))
    ld = f"{least / diag:.4f}" if least is not None else "-"
    print(f"| {name} | {d['counts']['faces']} | {s.get('sets_searched', '-')} | {k} | {ld} | {wall:.2f} | {verdict} |", flush=True)
ks = np.array([r[0] for r in rows]); walls = np.array([r[1] for r in rows])
lds = np.array([r[2] for r in rows if r[2] is not None])
print()
print(f"objects {len(rows)}, grasps per object: median {np.median(ks):.0f}, min {ks.min()}, "
      f"{int((ks == a.grasps).sum())} of {len(rows)} with all {a.grasps}")
print(f"least distance between two grasps / diagonal: min {lds.min():.4f}, median {np.median(lds):.4f}")
print(f"wall per object: median {np.median(walls):.2f} s, p95 {np.percentile(walls, 95):.2f} s, max {walls.max():.2f} s")
print(f"verified grasps per second overall: {total_grasps / total_wall:.1f} ({total_grasps} grasps in {total_wall:.1f} s)")
print(f"oracle: {checked} plans checked, {failed} failed")
