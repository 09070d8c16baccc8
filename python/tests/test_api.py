"""The Python API against the CLI: same reports, same errors, arrays in and out."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import quadgrasp
from conftest import MESHES, PLAN_MESHES, strip_timings

CUBE = MESHES / "cube.obj"


@pytest.mark.parametrize("name", PLAN_MESHES)
def test_plan_equals_cli_json(cli, tmp_path, name):
    expected = json.loads(cli("plan", MESHES / name, "--backend", "cpu", "--json", "-").stdout)
    plan = quadgrasp.load(MESHES / name).plan(backend="cpu")
    assert strip_timings(plan.to_dict()) == strip_timings(expected)
    assert json.loads(plan.to_json()) == plan.to_dict()


def test_plan_options_reach_the_planner(cli):
    args = dict(mu=0.5, top=3, com=(0.1, 0.0, -0.1), position="paper", contacts="paper", inset=0.1)
    expected = json.loads(
        cli("plan", CUBE, "--backend", "cpu", "--json", "-", "--mu", "0.5", "--top", "3", "--com", "0.1,0,-0.1",
            "--position", "paper", "--contacts", "paper", "--inset", "0.1").stdout
    )
    plan = quadgrasp.load(CUBE).plan(backend="cpu", **args)
    assert strip_timings(plan.to_dict()) == strip_timings(expected)
    assert len(plan.face_sets) == 3 and plan.mu == 0.5 and plan.position_mode == "paper"


def test_typed_results():
    plan = quadgrasp.load(MESHES / "cuboctahedron.obj").plan(backend="cpu")
    d = plan.to_dict()
    assert plan.counts == quadgrasp.Counts(**d["counts"]) and plan.counts.faces == 14
    g = plan.grasps[0]
    assert g.points.shape == g.normals.shape == g.forces.shape == (4, 3) and g.magnitudes.shape == (4,)
    np.testing.assert_array_equal(g.points, [c["point"] for c in d["grasps"][0]["contacts"]])
    assert g.force_closure and g.rule == "optimized" and g.metrics["epsilon_l1_m4"] > 0
    assert plan.face_sets[0].faces == tuple(d["face_sets"][0]["faces"])
    assert plan.face_sets[0].force_directions.shape == (4, 3)
    np.testing.assert_allclose(plan.center_of_mass, d["center_of_mass"])


def test_capacity_options_reach_the_planner(cli):
    expected = json.loads(
        cli("plan", CUBE, "--backend", "cpu", "--json", "-", "--optimize", "capacity",
            "--rank-by", "capacity_force", "--cone-frame", "world").stdout
    )
    plan = quadgrasp.load(CUBE).plan(backend="cpu", optimize="capacity", rank_by="capacity_force", cone_frame="world")
    assert strip_timings(plan.to_dict()) == strip_timings(expected)
    held = [g.metrics["capacity_force"] for g in plan.grasps]
    assert held == sorted(held, reverse=True) and plan.to_dict()["optimize"] == "capacity"
    g = plan.grasps[0]
    np.testing.assert_allclose(g.force_vectors, g.forces * g.magnitudes[:, None])
    assert 0 <= g.metrics["friction_ratio"] <= plan.mu
    with pytest.raises(ValueError, match="unknown metric"):
        quadgrasp.load(CUBE).plan(backend="cpu", rank_by="grip")


def test_screen_equals_cli(cli):
    path = MESHES / "truncated_octahedron.obj"
    expected = json.loads(cli("screen", path, "--backend", "cpu", "--json", "-").stdout)
    screen = quadgrasp.load(path).screen(backend="cpu")
    got = screen.to_dict()
    assert got.pop("mesh") == "truncated_octahedron.obj" and expected.pop("mesh") == str(path)
    assert strip_timings(got) == strip_timings(expected)
    assert screen.counts.sets == 1001 and screen.counts.position is not None
    assert quadgrasp.load(path).screen(backend="cpu", phase="orientation").counts.position is None


def test_faces_equal_cli(cli):
    path = MESHES / "l_bracket.off"
    expected = json.loads(cli("faces", path, "--json", "-").stdout)["faces"]
    faces = quadgrasp.load(path).faces()
    assert [f.id for f in faces] == [f["id"] for f in expected]
    for f, e in zip(faces, expected):
        np.testing.assert_array_equal(f.normal, e["normal"])
        np.testing.assert_array_equal(f.vertices, e["vertices"])


def test_numpy_arrays_give_the_loaded_object():
    loaded = quadgrasp.load(MESHES / "hexagonal_prism.obj")
    for faces in (loaded.triangles, loaded.triangles.astype(np.int32), loaded.triangles.tolist()):
        obj = quadgrasp.Object(loaded.vertices, faces, name="hexagonal_prism.obj")
        assert len(obj) == len(loaded) == 8
        assert strip_timings(obj.plan(backend="cpu").to_dict()) == strip_timings(loaded.plan(backend="cpu").to_dict())


def test_inward_winding_is_reoriented():
    cube = quadgrasp.load(CUBE)
    flipped = quadgrasp.Object(cube.vertices, cube.triangles[:, ::-1], name="cube.obj")
    assert flipped.volume == pytest.approx(cube.volume)
    a, b = flipped.plan(backend="cpu").to_dict(), cube.plan(backend="cpu").to_dict()
    # the winding changes which vertex each face starts at (vertices are numbered by first use), and so
    # how the metrics' pyramids are turned; the sets, the classes and the paper-rule contacts do not move
    assert a["counts"] == b["counts"] and a["face_sets"] == b["face_sets"]
    # (the optimised grasp maximises ε on those pyramids, so it may land elsewhere, verified all the same)
    assert [(g["rule"], g["faces"], g["force_closure"]) for g in a["grasps"]] == [
        (g["rule"], g["faces"], g["force_closure"]) for g in b["grasps"]
    ]
    assert [g["type"] for g in a["grasps"][1:]] == [g["type"] for g in b["grasps"][1:]]
    for g, h in zip(a["grasps"], b["grasps"]):
        if g["rule"] == "paper":
            np.testing.assert_allclose([c["point"] for c in g["contacts"]], [c["point"] for c in h["contacts"]], atol=1e-12)


def test_trimesh_input():
    trimesh = pytest.importorskip("trimesh")
    mesh = trimesh.load(MESHES / "cuboctahedron.obj", process=False, force="mesh")
    obj = quadgrasp.Object.from_trimesh(mesh, name="cuboctahedron.obj")
    ref = quadgrasp.load(MESHES / "cuboctahedron.obj")
    assert len(obj) == 14
    assert obj.plan(backend="cpu").to_dict()["face_sets"] == ref.plan(backend="cpu").to_dict()["face_sets"]
    assert len(quadgrasp.Object.from_trimesh(trimesh.creation.box())) == 6


def test_pickle_round_trip():
    import pickle

    obj = quadgrasp.load(CUBE)
    copy = pickle.loads(pickle.dumps(obj))
    assert copy.name == obj.name and len(copy) == len(obj)
    np.testing.assert_array_equal(copy.vertices, obj.vertices)


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        (np.zeros((4, 2)), [[0, 1, 2]], "(n, 3)"),
        (np.zeros((4, 3)), [[0, 1]], "(m, 3)"),
        (np.zeros((4, 3)), [[0.0, 1.0, 2.0]], "integer"),
        ("cube", "cube+8", "out of range"),
        ("cube", "cube-9", "negative index"),
        ("cube-nan", "cube", "non-finite"),
        ("cube", "cube-open", "open mesh"),
        ("cube+apex", "cube+fin", "non-manifold"),
        (np.zeros((0, 3)), np.zeros((0, 3), dtype=int), "empty mesh"),
    ],
)
def test_bad_arrays_raise_value_error(vertices, faces, message):
    cube = quadgrasp.load(CUBE)
    v, t = cube.vertices.copy(), cube.triangles.copy()
    if isinstance(vertices, str):
        if vertices == "cube-nan":
            v[3, 1] = np.nan
        if vertices == "cube+apex":
            v = np.vstack([v, [[0.0, 0.0, 5.0]]])
        vertices = v
    if isinstance(faces, str):
        faces = {
            "cube": t,
            "cube+8": np.where(t == 7, 8, t),
            "cube-9": np.where(t == 7, -9, t),
            "cube-open": t[:-1],
            # a fin on one edge: that edge has three triangles
            "cube+fin": np.vstack([t, [[t[0][0], t[0][1], 8]]]),
        }[faces]
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace("+", r"\+")):
        quadgrasp.Object(vertices, faces)


def test_bad_files_and_arguments(tmp_path):
    with pytest.raises(FileNotFoundError, match="no_such.obj: cannot read"):
        quadgrasp.load(tmp_path / "no_such.obj")
    bad = tmp_path / "flat.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match="flat.obj: "):
        quadgrasp.load(bad)
    cube = quadgrasp.load(CUBE)
    for kwargs, message in [
        (dict(mu=-1), "friction coefficient must be a number > 0"),
        (dict(mu=float("nan")), "friction coefficient"),
        (dict(inset=1.5), "--inset must be in"),
        (dict(position="nope"), "unknown position mode"),
        (dict(contacts="nope"), "unknown contact rule"),
        (dict(backend="nope"), "unknown backend"),
        (dict(top=-1), "top must be a non-negative integer"),
        (dict(com=(1, 2)), "com must be three finite numbers"),
    ]:
        with pytest.raises(ValueError, match=message):
            cube.plan(**kwargs)
    with pytest.raises(ValueError, match="unknown phase"):
        cube.screen(phase="nope")


def test_evaluate_matches_the_plan():
    obj = quadgrasp.load(MESHES / "cuboctahedron.obj")
    plan = obj.plan(backend="cpu")
    g = plan.grasps[0]
    report = quadgrasp.evaluate(obj, g.points, forces=g.forces)
    assert report["force_closure"] is True
    assert report["metrics"] == g.metrics
    assert [c["face"] for c in report["contacts"]] == list(g.faces)
    assert report["face_set"]["rank"] == g.face_set_rank
    with pytest.raises(ValueError, match="needs 4 contacts"):
        quadgrasp.evaluate(obj, g.points[:3])
    with pytest.raises(ValueError, match="finite"):
        quadgrasp.evaluate(obj, np.where(np.eye(4, 3) > 0, np.nan, g.points))
    with pytest.raises(ValueError, match="not on the surface"):
        quadgrasp.evaluate(obj, g.points * 0.5)


def test_gil_is_released_during_a_plan():
    obj = quadgrasp.load(MESHES / "truncated_icosahedron.obj")
    done = threading.Event()
    ticks = 0

    def work():
        obj.plan(backend="cpu")
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # with the GIL held for the whole plan this thread could not have run in between
    assert ticks > 20


def test_ctrl_c_interrupts_a_long_plan():
    code = (
        "import sys, quadgrasp\n"
        f"o = quadgrasp.load({str(MESHES / 'icosphere_3.obj')!r})\n"
        "print('started', flush=True)\n"
        "o.plan(backend='cpu', search='exhaustive', approximate='off', time_limit=None)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "started"
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode != 0 and "KeyboardInterrupt" in err


def test_a_best_first_search_runs_its_bound_pass_on_the_gpu_backend():
    obj = quadgrasp.load(MESHES / "tetrakis_hexahedron.obj")
    cpu = obj.plan(backend="cpu", search="best-first")
    try:
        gpu = obj.plan(backend="gpu", search="best-first")
    except RuntimeError as e:
        pytest.skip(f"no GPU adapter: {e}")
    assert cpu.backend == "cpu" and gpu.backend.startswith("gpu (")
    assert gpu.to_dict()["counts"]["search"]["pruned_by_gpu"] > 0
    assert gpu.to_dict()["face_sets"] == cpu.to_dict()["face_sets"]


DEFECTS = MESHES.parent.parent / "tests" / "fixtures" / "defects"


def test_duplicate_and_folded_triangles_are_fixed_at_load():
    cube = quadgrasp.load(CUBE)
    v, t = cube.vertices, cube.triangles
    # the same surface twice over in places, and a fold: the cube
    doubled = quadgrasp.Object(v, np.vstack([t, t[:2], [[0, 5, 3], [0, 3, 5]]]))
    assert len(doubled) == len(cube) and doubled.volume == pytest.approx(cube.volume, rel=1e-12)


def test_time_limit_and_approximate_reach_the_planner(cli):
    ico = MESHES / "icosphere_3.obj"
    plan = quadgrasp.load(ico).plan(backend="cpu")
    d = plan.to_dict()
    assert d["approximation"]["faces_before"] == 1280 and d["approximation"]["faces_after"] <= 48
    assert d["approximation"]["grasps_certified"] == len(plan.grasps) >= 1
    expected = json.loads(cli("plan", ico, "--backend", "cpu", "--json", "-").stdout)
    assert strip_timings(d) == strip_timings(expected)
    off = quadgrasp.load(MESHES / "cube.obj").plan(backend="cpu", time_limit=None, approximate="off")
    assert strip_timings(off.to_dict()) == strip_timings(quadgrasp.load(CUBE).plan(backend="cpu").to_dict())
    on = quadgrasp.load(CUBE).plan(backend="cpu", approximate="on").to_dict()
    assert on["approximation"]["faces_after"] == 6
    cube = quadgrasp.load(CUBE)
    with pytest.raises(ValueError, match="time_limit must be"):
        cube.plan(time_limit=0)
    with pytest.raises(ValueError, match="unknown approximate"):
        cube.plan(approximate="nope")


def test_repair_plans_on_a_surface_that_is_not_one_solid(cli):
    box = DEFECTS / "open_box.obj"
    with pytest.raises(ValueError, match="open mesh.*--repair"):
        quadgrasp.load(box)
    obj = quadgrasp.load(box, repair=True)
    plan = obj.plan(backend="cpu").to_dict()
    assert plan["repair"]["solid"] == "convex-hull" and plan["repair"]["max_distance"] == pytest.approx(0.5)
    expected = json.loads(cli("plan", box, "--repair", "--backend", "cpu", "--json", "-").stdout)
    assert strip_timings(plan) == strip_timings(expected)
    assert all(c["point"][2] < 1 - 1e-9 for g in plan["grasps"] for c in g["contacts"])
    # pickled as its arrays, and taken as it stands again on the other side
    import pickle

    copy = pickle.loads(pickle.dumps(obj))
    assert strip_timings(copy.plan(backend="cpu").to_dict())["repair"] == plan["repair"]
