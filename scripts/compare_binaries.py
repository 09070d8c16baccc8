#!/usr/bin/env python3
"""Two quadgrasp binaries on the same real objects, alternated: for each of the first COUNT pybullet
random objects (the cache of scripts/real_objects.sh), `plan MESH --backend cpu --top 1 --json ...`
with each binary, then ε_L1 (m = 4) of the optimised grasp and `timings_ms.contacts` of both, and at
the end the ratios new/old of ε (min, median, max) and the median contact times.

    scripts/compare_binaries.py OLD_BINARY NEW_BINARY [COUNT=30]

Build the old one from another commit with e.g. `git worktree add /tmp/old REV && cd /tmp/old &&
cargo build --release`.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile


def plan(binary, mesh, out):
    run = subprocess.run([binary, "plan", mesh, "--backend", "cpu", "--top", "1", "--json", out], capture_output=True)
    if run.returncode != 0:
        return None
    report = json.load(open(out))
    optimised = [g for g in report["grasps"] if g["rule"] == "optimized"]
    eps = optimised[0]["metrics"]["epsilon_l1_m4"] if optimised else None
    return eps, report["timings_ms"]["contacts"]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    old, new = sys.argv[1], sys.argv[2]
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 30
    cache = os.environ.get("QUADGRASP_REAL_CACHE", os.path.expanduser("~/.cache/quadgrasp-real"))
    root = os.path.join(cache, "pybullet_data", "random_urdfs")
    if not os.path.isdir(root):
        sys.exit(f"no objects under {root}: run scripts/real_objects.sh once")
    meshes = [os.path.join(root, k, k + ".obj") for k in sorted(os.listdir(root))][:count]
    rows = []
    print("| object | ε old | ε new | new/old | contacts old (ms) | contacts new (ms) |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "plan.json")
        for mesh in meshes:
            a, b = plan(old, mesh, out), plan(new, mesh, out)
            if not (a and b and a[0] and b[0]):
                print(f"| {os.path.basename(mesh)} | no optimised grasp from one of the binaries | | | | |")
                continue
            rows.append((a, b))
            print(f"| {os.path.basename(mesh)} | {a[0]:.5f} | {b[0]:.5f} | {b[0] / a[0]:.3f} | {a[1]:.1f} | {b[1]:.1f} |")
    if rows:
        ratios = [b[0] / a[0] for a, b in rows]
        print(f"\n{len(rows)} objects: ε new/old min {min(ratios):.3f}, median {statistics.median(ratios):.3f}, "
              f"max {max(ratios):.3f}; contacts median {statistics.median(a[1] for a, _ in rows):.1f} → "
              f"{statistics.median(b[1] for _, b in rows):.1f} ms")


if __name__ == "__main__":
    main()
