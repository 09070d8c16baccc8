"""`quadgrasp mjcf` scenes in MuJoCo (skipped without the `mujoco` package; CI installs it).

Each scene holds the object with four fingertips on slide joints pushing with the planned normal forces
(constant-force actuators). A load of LOAD_FRACTION of the grasp's capacity_force (the fixed-squeeze
capacity: the force the grasp resists in its worst direction, as a fraction of the squeeze), applied as
gravity along +-x, +-y, +-z, must move the object by less than 2 % of its diagonal in 1 s; and a
non-closure control, two opposite fingers, must drop it under a load along their axis.
"""

import json

import numpy as np
import pytest

from conftest import MESHES, PLAN_MESHES

mujoco = pytest.importorskip("mujoco")

LOAD_FRACTION = 0.5  # of the grasp's capacity_force (itself a fraction of the squeeze)
MOVE_LIMIT = 0.02  # of the diagonal
SECONDS = 1.0
GRASPS = 3
DIRECTIONS = [np.array(v, float) for v in ([1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1])]


def surface_points(m, d):
    """World positions of the vertices of the object's collision meshes."""
    pts = []
    for g in range(m.ngeom):
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
            continue
        k = m.geom_dataid[g]
        start, n = m.mesh_vertadr[k], m.mesh_vertnum[k]
        v = m.mesh_vert[start : start + n]
        pts.append(d.geom_xpos[g] + v @ d.geom_xmat[g].reshape(3, 3).T)
    return np.concatenate(pts)


def largest_move(xml_path, gravity):
    """The largest displacement of an object vertex after SECONDS under `gravity`, and the diagonal."""
    m = mujoco.MjModel.from_xml_path(str(xml_path))
    m.opt.gravity[:] = gravity
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    p0 = surface_points(m, d)
    diag = np.linalg.norm(p0.max(axis=0) - p0.min(axis=0))
    for _ in range(int(round(SECONDS / m.opt.timestep))):
        mujoco.mj_step(m, d)
    return np.linalg.norm(surface_points(m, d) - p0, axis=1).max(), diag


def squeeze_and_mass(xml_path):
    m = mujoco.MjModel.from_xml_path(str(xml_path))
    return m.actuator_biasprm[:, 0].sum(), m.body("object").mass[0]


@pytest.mark.parametrize("name", PLAN_MESHES)
def test_planned_grasps_hold_the_object_in_mujoco(cli, tmp_path, name):
    mesh = MESHES / name
    plan_path = tmp_path / "plan.json"
    cli("plan", mesh, "--grasps", GRASPS, "--backend", "cpu", "--json", plan_path)
    plan = json.loads(plan_path.read_text())
    assert plan["grasps"], name
    for k, g in enumerate(plan["grasps"]):
        capacity = g["metrics"]["capacity_force"]
        assert capacity and capacity > 0, (name, k)
        scene = tmp_path / f"scene{k}.xml"
        cli("mjcf", mesh, plan_path, "--grasp", k, "--out", scene)
        squeeze, mass = squeeze_and_mass(scene)
        load = LOAD_FRACTION * capacity * squeeze  # newtons
        for u in DIRECTIONS:
            moved, diag = largest_move(scene, u * load / mass)
            assert moved < MOVE_LIMIT * diag, f"{name} grasp {k}: moved {moved / diag:.2%} of the diagonal under {u}"


def test_two_opposite_fingers_do_not_hold_the_object(cli, tmp_path):
    """The control: two fingers on opposite faces of the cube through its centre. Friction holds a
    load across their axis, but their constant normal forces cannot resist one along it."""
    mesh = MESHES / "cube.obj"
    plan_path = tmp_path / "plan.json"
    cli("plan", mesh, "--grasps", 1, "--backend", "cpu", "--json", plan_path)
    plan = json.loads(plan_path.read_text())
    top, bottom = [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]
    plan["grasps"] = [
        dict(
            plan["grasps"][0],
            contacts=[
                {"face": 0, "point": top, "normal": bottom, "force": bottom},
                {"face": 1, "point": bottom, "normal": top, "force": top},
            ],
            magnitudes=[1.0, 1.0, 0.0, 0.0],
            metrics=None,
        )
    ]
    control = tmp_path / "control.json"
    control.write_text(json.dumps(plan))
    scene = tmp_path / "control.xml"
    squeeze = 100.0
    cli("mjcf", mesh, control, "--squeeze", squeeze, "--out", scene)
    _, mass = squeeze_and_mass(scene)
    load = 0.05 * squeeze  # far below what the four-finger grasps hold (their capacity_force ~ 0.065)
    moves = {tuple(u): largest_move(scene, u * load / mass) for u in DIRECTIONS}
    held = {u: moved < MOVE_LIMIT * diag for u, (moved, diag) in moves.items()}
    assert not held[(0.0, 0.0, 1.0)] and not held[(0.0, 0.0, -1.0)], moves
    assert held[(1.0, 0.0, 0.0)], moves  # friction across the axis: the scene's contacts do work
