"""`Object.plan(grasps=K)` and the plan's arrays."""

import json

import numpy as np
import pytest

import quadgrasp
from conftest import MESHES, strip_timings


def test_many_grasps_equal_the_cli_and_come_as_arrays(cli, tmp_path):
    mesh = MESHES / "cuboctahedron.obj"
    plan = quadgrasp.load(mesh).plan(grasps=25, backend="cpu")
    out = tmp_path / "plan.json"
    cli("plan", mesh, "--grasps", 25, "--backend", "cpu", "--json", out)
    assert strip_timings(plan.to_dict()) == strip_timings(json.loads(out.read_text()))
    k = len(plan.grasps)
    assert k == 25 and plan.distinct["emitted"] == 25 and plan.distinct["asked"] == 25
    for name in ("points", "normals", "forces", "force_vectors"):
        assert getattr(plan, name).shape == (k, 4, 3), name
    assert plan.magnitudes.shape == (k, 4) and plan.grasp_faces.shape == (k, 4)
    for i, g in enumerate(plan.grasps):
        assert np.array_equal(plan.points[i], g.points)
        assert np.array_equal(plan.normals[i], g.normals)
        assert np.array_equal(plan.forces[i], g.forces)
        assert np.array_equal(plan.force_vectors[i], g.force_vectors)
        assert tuple(plan.grasp_faces[i]) == g.faces
        for key, values in plan.metrics.items():
            assert values.shape == (k,)
            want = g.metrics[key]
            assert (np.isnan(values[i]) and want is None) or values[i] == want
    eps = plan.metrics["epsilon_l1_m4"]
    assert np.all(np.diff(eps) <= 0)  # most robust first
    assert len({tuple(f) for f in plan.grasp_faces}) > 5  # over many face sets


def test_rank_aliases_distance_and_npz(tmp_path):
    obj = quadgrasp.load(MESHES / "truncated_octahedron.obj")
    plan = obj.plan(grasps=8, rank_by="min_mu", backend="cpu")
    assert plan.distinct["rank_by"] == "min_mu"
    assert np.all(np.diff(plan.metrics["min_mu"]) >= 0)  # the least friction needed first
    one = obj.plan(grasps=8, grasp_distance=5.0, backend="cpu")
    assert len(one.grasps) == 1 and one.distinct["emitted"] == 1
    path = tmp_path / "g.npz"
    plan.save_npz(path)
    a = np.load(path)
    assert np.array_equal(a["points"], plan.points) and np.array_equal(a["metric_min_mu"], plan.metrics["min_mu"])
    with pytest.raises(ValueError):
        obj.plan(grasps=0)
    with pytest.raises(ValueError):
        obj.plan(grasps=3, grasp_distance=-1.0)
    with pytest.raises(ValueError):
        obj.plan(grasps=3, rank_by="robustness")


def test_a_plain_plan_has_arrays_and_no_summary():
    plan = quadgrasp.load(MESHES / "cube.obj").plan(backend="cpu")
    assert plan.distinct is None and "distinct" not in plan.to_dict()
    assert plan.points.shape == (len(plan.grasps), 4, 3)
