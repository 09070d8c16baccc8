#!/usr/bin/env python3
"""Best-first against exhaustive on turned, moved and scaled float32 copies of simple solids.

Each round takes a bundled mesh (or a trimesh cylinder, cone or thin box), applies a random rotation,
a translation of size 0.01, 1 or 100 and a scale of 0.001, 1 or 1000, writes it as a (float32) STL and
plans it with `--search best-first` and `--search exhaustive` at a random μ: the two face-set lists must
be equal, number for number. Float32 faces are not quite planar; this is how two bugs of the face-set
hull were found (docs/method.md §1.5). Needs numpy and trimesh.

    scripts/turned_float32_check.py [ROUNDS=40] [SEED=0] [BIN=target/release/quadgrasp]
"""
import json, os, subprocess, sys, tempfile

import numpy as np
import trimesh

here = os.path.dirname(os.path.abspath(__file__))
rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 40
rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 0)
binary = sys.argv[3] if len(sys.argv) > 3 else os.path.join(here, "..", "target", "release", "quadgrasp")
meshes = os.path.join(here, "..", "examples", "meshes")
solids = [(f, trimesh.load(os.path.join(meshes, f), force="mesh", process=False)) for f in (
    "cube.obj", "tetrahedron.obj", "octahedron.obj", "cuboctahedron.obj", "hexagonal_prism.obj",
    "triangular_prism.obj", "l_bracket.obj", "plate_with_hole.obj", "truncated_octahedron.obj",
    "tetrakis_hexahedron.obj")]
for sides in (8, 12, 20):
    solids.append((f"cylinder {sides}", trimesh.creation.cylinder(radius=0.03, height=0.1, sections=sides)))
    solids.append((f"cone {sides}", trimesh.creation.cone(radius=0.04, height=0.08, sections=sides)))
solids.append(("thin box", trimesh.creation.box([1, 0.05, 0.3])))
work = tempfile.mkdtemp()
bad = 0
for r in range(rounds):
    name, mesh = solids[rng.integers(len(solids))]
    mesh = mesh.copy()
    turn = trimesh.transformations.random_rotation_matrix(rng.random(3))
    turn[:3, 3] = rng.normal(size=3) * rng.choice([0.01, 1, 100])
    mesh.apply_transform(turn)
    mesh.apply_scale(float(rng.choice([0.001, 1, 1000])))
    stl = os.path.join(work, f"round_{r}.stl")
    mesh.export(stl)
    mu = str(rng.choice([0.2, 0.36, 0.8]))
    found = {}
    for search in ("best-first", "exhaustive"):
        out = os.path.join(work, search + ".json")
        run = subprocess.run([binary, "plan", stl, "--mu", mu, "--search", search, "--json", out],
                             capture_output=True, text=True)
        found[search] = (run.returncode, json.load(open(out))["face_sets"] if run.returncode == 0 else run.stderr)
    if found["best-first"] != found["exhaustive"]:
        bad += 1
        print(f"round {r}: {name}, μ {mu}: best-first and exhaustive differ (kept {stl})")
    else:
        os.remove(stl)
print(f"{rounds} rounds, {bad} differ")
sys.exit(1 if bad else 0)
