#!/usr/bin/env bash
# The best-first search with and without the GPU's bound pass, on the same meshes: for each mesh,
# `plan MESH --search best-first --backend cpu|gpu --json ...` in turn, with wall time, peak RSS, the
# sets the CPU bounded, the sets the device left out, the grown hulls, the backend, and whether both
# runs gave the same face sets and grasps. Any adapter counts (`--backend gpu` takes lavapipe too, which
# runs on the same CPU cores and so says nothing of a real GPU's speed).
#
#   scripts/gpu_bound_pass.sh [MESH...]   (default: icosphere_1 and pybullet 008, 045, 074 from the
#                                          cache of scripts/real_objects.sh, where it has them)
set -euo pipefail
cd "$(dirname "$0")/.."
cache="${QUADGRASP_REAL_CACHE:-$HOME/.cache/quadgrasp-real}/pybullet_data/random_urdfs"
meshes=("$@")
if [ ${#meshes[@]} -eq 0 ]; then
  meshes=(examples/meshes/icosphere_1.obj)
  for k in 008 045 074; do
    [ -f "$cache/$k/$k.obj" ] && meshes+=("$cache/$k/$k.obj")
  done
fi
cargo build --release --quiet
bin=target/release/quadgrasp
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '| mesh | faces | backend | plan s | peak RSS MB | bounded on the CPU | left out on the device | grown hulls | same sets and grasps |\n|---|---|---|---|---|---|---|---|---|\n'
for m in "${meshes[@]}"; do
  for be in cpu gpu; do
    /usr/bin/time -f "%e %M" -o "$out/$be.time" "$bin" plan "$m" --search best-first --backend "$be" \
      --json "$out/$be.json" >/dev/null 2>"$out/err" || { echo "$m ($be): $(tail -1 "$out/err")"; continue 2; }
  done
  python3 - "$m" "$out" <<'PY'
import json, os, sys
mesh, out = sys.argv[1:]
runs = {be: json.load(open(f"{out}/{be}.json")) for be in ("cpu", "gpu")}
same = all(runs["cpu"][k] == runs["gpu"][k] for k in ("face_sets", "grasps"))
for be, r in runs.items():
    wall, rss = open(f"{out}/{be}.time").read().split()[-2:]
    c = r["counts"]["search"]
    print(f"| {os.path.basename(mesh)} | {r['counts']['faces']} | {r['backend']} | {wall} | {int(rss) / 1024:.0f} | "
          f"{c['bounded']:,} | {c['pruned_by_gpu']:,} | {c['grown_hulls']:,} | {'yes' if same else 'NO'} |")
PY
done
