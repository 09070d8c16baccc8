"""quadgrasp: four-finger force-closure grasps on polyhedral objects (Prado & Suárez 2008).

The planner is the Rust library behind the ``quadgrasp`` command line; this package calls it with
the GIL released and returns typed results whose ``to_dict()`` / ``to_json()`` are the CLI's JSON::

    import quadgrasp
    obj = quadgrasp.load("examples/meshes/cuboctahedron.obj")
    plan = obj.plan(mu=0.36)
    best = plan.grasps[0]
    print(best.type, best.points, best.metrics["epsilon_l1_m4"])

Bad meshes and bad arguments raise ``ValueError`` with the CLI's message; Ctrl-C interrupts a
long screen with ``KeyboardInterrupt``. ``quadgrasp.ray`` plans many objects on a Ray cluster.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__all__ = [
    "Counts",
    "Face",
    "FaceSet",
    "Grasp",
    "Object",
    "Plan",
    "Screen",
    "evaluate",
    "grasp_arrays",
    "load",
]

PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Face:
    """A planar convex face: ``normal`` is the inward unit normal, ``vertices`` (k, 3) are
    counter-clockwise seen from outside."""

    id: int
    normal: np.ndarray
    vertices: np.ndarray

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "Face":
        return cls(d["id"], np.array(d["normal"], dtype=float), np.array(d["vertices"], dtype=float))


@dataclass(frozen=True)
class Counts:
    """Table 1 of the paper: faces (N_C), 4-face sets (N_SC), orientation survivors (N_OC) and sets
    passing the position phase too (N_PC; ``None`` when only the orientation phase ran)."""

    faces: int
    sets: int
    orientation: Optional[int]
    position: Optional[int]
    #: What a best-first plan's search did (``None`` for screens and exhaustive plans): then
    #: ``orientation`` and ``position`` are ``None``, since not every set reached those tests.
    search: Optional[dict] = None


@dataclass(frozen=True)
class FaceSet:
    """A valid set of four faces with its quality Q = q1·q2·q3 and force directions n_f (4, 3)."""

    rank: int
    faces: Tuple[int, int, int, int]
    quality: float
    q1: float
    q2: float
    q3: float
    types: List[str]
    force_directions: np.ndarray

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "FaceSet":
        return cls(
            d["rank"],
            tuple(d["faces"]),
            d["quality"],
            d["q1"],
            d["q2"],
            d["q3"],
            list(d["types"]),
            np.array(d["force_directions"], dtype=float),
        )


@dataclass(frozen=True)
class Grasp:
    """A verified grasp: contacts ``points`` (4, 3) on ``faces``, the faces' inward ``normals``
    (4, 3), unit force directions ``forces`` (4, 3) and their ``magnitudes`` (4,) (Σ λ_i n_fi = 0,
    Σ λ_i = 4); the planned forces are ``force_vectors``."""

    face_set_rank: int
    type: str
    rule: str
    faces: Tuple[int, int, int, int]
    points: np.ndarray
    normals: np.ndarray
    forces: np.ndarray
    magnitudes: np.ndarray
    equilibrium_residual: float
    force_closure: bool
    metrics: Optional[Dict[str, Any]]

    @property
    def force_vectors(self) -> np.ndarray:
        """The planned contact forces (4, 3): ``magnitudes[i] * forces[i]``."""
        return self.forces * self.magnitudes[:, None]

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "Grasp":
        c = d["contacts"]
        return cls(
            d["face_set_rank"],
            d["type"],
            d.get("rule", "paper"),
            tuple(d["faces"]),
            np.array([x["point"] for x in c], dtype=float),
            np.array([x["normal"] for x in c], dtype=float),
            np.array([x["force"] for x in c], dtype=float),
            np.array(d["magnitudes"], dtype=float),
            d["equilibrium_residual"],
            d["force_closure"],
            d.get("metrics"),
        )


class _Report:
    """Results backed by the JSON the CLI writes: ``to_json()`` is that text, ``to_dict()`` its value."""

    def __init__(self, text: str):
        self._text = text
        self._dict = json.loads(text)

    def to_json(self) -> str:
        """The CLI's JSON (``--json``), pretty-printed, without the final newline."""
        return self._text

    def to_dict(self) -> Dict[str, Any]:
        """The CLI's JSON as Python values (a fresh copy)."""
        return json.loads(self._text)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self._dict.get('mesh')!r}: {self.counts}>"

    @property
    def mesh(self) -> str:
        return self._dict["mesh"]

    @property
    def mu(self) -> float:
        return self._dict["mu"]

    @property
    def backend(self) -> str:
        return self._dict["backend"]

    @property
    def position_mode(self) -> str:
        return self._dict["position_mode"]

    @property
    def counts(self) -> Counts:
        return Counts(**self._dict["counts"])

    @property
    def timings_ms(self) -> Dict[str, float]:
        return dict(self._dict["timings_ms"])


def grasp_arrays(report: Dict[str, Any]) -> Dict[str, np.ndarray]:
    """The grasps of a ``plan --json`` report (or a ``--jsonl`` line) as arrays, K grasps in the
    report's order: ``points``, ``normals``, ``forces`` (unit directions), ``force_vectors``
    (planned forces) (K, 4, 3); ``magnitudes`` (K, 4); ``grasp_faces`` (K, 4) int; ``face_set_rank``
    (K,) int; ``quality`` (K,), the Q of each grasp's face set; ``force_closure`` (K,) bool;
    ``equilibrium_residual`` (K,); and ``metric_<key>`` (K,) for every metric, NaN where null."""
    grasps = report.get("grasps") or []
    k = len(grasps)
    quality = {s["rank"]: s["quality"] for s in report.get("face_sets") or []}

    def stack(key: str) -> np.ndarray:
        return np.array([[c[key] for c in g["contacts"]] for g in grasps], dtype=float).reshape(k, 4, 3)

    out: Dict[str, np.ndarray] = {
        "points": stack("point"),
        "normals": stack("normal"),
        "forces": stack("force"),
        "magnitudes": np.array([g["magnitudes"] for g in grasps], dtype=float).reshape(k, 4),
        "grasp_faces": np.array([g["faces"] for g in grasps], dtype=np.int64).reshape(k, 4),
        "face_set_rank": np.array([g["face_set_rank"] for g in grasps], dtype=np.int64),
        "quality": np.array([quality.get(g["face_set_rank"], np.nan) for g in grasps], dtype=float),
        "force_closure": np.array([g["force_closure"] for g in grasps], dtype=bool),
        "equilibrium_residual": np.array([g["equilibrium_residual"] for g in grasps], dtype=float),
    }
    out["force_vectors"] = out["forces"] * out["magnitudes"][:, :, None]
    keys = sorted({key for g in grasps for key in (g.get("metrics") or {})})
    for key in keys:
        values = [(g.get("metrics") or {}).get(key) for g in grasps]
        out["metric_" + key] = np.array([np.nan if v is None else v for v in values], dtype=float)
    return out


class Plan(_Report):
    """The result of :meth:`Object.plan`: the ``quadgrasp plan --json`` report, typed.

    Beside the objects (``grasps``, ``face_sets``), the grasps as arrays, K grasps in order:
    ``points``, ``normals``, ``forces`` (unit force directions) and ``force_vectors`` (K, 4, 3),
    ``magnitudes`` (K, 4), ``grasp_faces`` (K, 4), and ``metrics``, a dict of (K,) arrays (NaN where a
    value is null). ``distinct`` is the summary of ``plan(grasps=K)`` (``None`` without it)."""

    def __init__(self, text: str):
        super().__init__(text)
        d = self._dict
        self.center_of_mass: np.ndarray = np.array(d["center_of_mass"], dtype=float)
        self.torque_scale: float = d["torque_scale"]
        self.faces: List[Face] = [Face._from(f) for f in d["faces"]]
        self.face_sets: List[FaceSet] = [FaceSet._from(s) for s in d["face_sets"]]
        self.grasps: List[Grasp] = [Grasp._from(g) for g in d["grasps"]]
        self.distinct: Optional[Dict[str, Any]] = d.get("distinct")
        a = grasp_arrays(d)
        self._arrays = a
        self.points: np.ndarray = a["points"]
        self.normals: np.ndarray = a["normals"]
        self.forces: np.ndarray = a["forces"]
        self.force_vectors: np.ndarray = a["force_vectors"]
        self.magnitudes: np.ndarray = a["magnitudes"]
        self.grasp_faces: np.ndarray = a["grasp_faces"]
        self.metrics: Dict[str, np.ndarray] = {k[len("metric_") :]: v for k, v in a.items() if k.startswith("metric_")}

    def arrays(self) -> Dict[str, np.ndarray]:
        """Every array of :func:`grasp_arrays` (fresh copies), e.g. for ``np.savez``."""
        return {k: v.copy() for k, v in self._arrays.items()}

    def save_npz(self, path: PathLike) -> None:
        """Writes :meth:`arrays` to a compressed ``.npz`` file."""
        np.savez_compressed(os.fspath(path), **self._arrays)


class Screen(_Report):
    """The result of :meth:`Object.screen`: the ``quadgrasp screen --json`` summary, typed."""

    def __init__(self, text: str):
        super().__init__(text)
        self.best_sets: List[FaceSet] = [FaceSet._from(s) for s in self._dict["best_sets"]]


def _vec3(value: Any, what: str) -> Optional[Tuple[float, float, float]]:
    if value is None:
        return None
    a = np.asarray(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be three finite numbers, got {value!r}")
    return (float(a[0]), float(a[1]), float(a[2]))


def _points(value: Any, what: str) -> Optional[List[List[float]]]:
    if value is None:
        return None
    a = np.asarray(value, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{what} must be an (k, 3) array, got shape {a.shape}")
    return a.tolist()


def _count(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{what} must be a non-negative integer, got {value!r}")
    return int(value)


class Object:
    """A polyhedral object: a closed, manifold triangle mesh split into planar convex faces.

    ``Object(vertices, faces)`` takes an (n, 3) float array of vertices and an (m, 3) integer array
    of triangles (any winding: the mesh is oriented outward); it is validated like a mesh file.
    """

    __slots__ = ("_native",)

    def __init__(self, vertices: Any, faces: Any, name: str = "object", repair: bool = False):
        v = np.ascontiguousarray(vertices, dtype=np.float64)
        f = np.asarray(faces)
        if v.ndim != 2 or v.shape[1] != 3:
            raise ValueError(f"vertices must be an (n, 3) array, got shape {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3:
            raise ValueError(f"faces must be an (m, 3) array of vertex indices, got shape {f.shape}")
        if f.size and f.dtype.kind not in "iu":
            raise ValueError(f"faces must hold integer vertex indices, got dtype {f.dtype}")
        if f.dtype.kind == "u" and f.size and f.max() > np.iinfo(np.int64).max:
            raise ValueError("vertex index out of range")
        f = np.ascontiguousarray(f, dtype=np.int64)
        self._native = _native.from_arrays(v, f, str(name), bool(repair))

    @classmethod
    def _wrap(cls, native: Any) -> "Object":
        obj = cls.__new__(cls)
        obj._native = native
        return obj

    @classmethod
    def from_trimesh(cls, mesh: Any, name: Optional[str] = None) -> "Object":
        """An object from a ``trimesh.Trimesh`` (its ``vertices`` and ``faces``)."""
        if name is None:
            name = (getattr(mesh, "metadata", None) or {}).get("file_name") or "object"
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), name=name)

    def __reduce__(self):
        # pickled as its welded mesh (for Ray and multiprocessing); rebuilt and re-validated on load
        return (Object, (self.vertices, self.triangles, self.name, self._native.repaired))

    def __repr__(self) -> str:
        return f"<quadgrasp.Object {self.name!r}: {len(self)} faces>"

    def __len__(self) -> int:
        return self._native.face_count

    @property
    def name(self) -> str:
        """File name for a loaded object; the given name otherwise (the report's ``mesh``)."""
        return self._native.name

    @property
    def vertices(self) -> np.ndarray:
        """Welded vertices, (n, 3) float64."""
        return self._native.vertices

    @property
    def triangles(self) -> np.ndarray:
        """Outward-wound triangles, (m, 3) int64."""
        return self._native.triangles

    @property
    def center_of_mass(self) -> np.ndarray:
        """Volume centroid (uniform density)."""
        return self._native.center_of_mass

    @property
    def volume(self) -> float:
        return self._native.volume

    def faces(self) -> List[Face]:
        """The planar convex faces, as ``quadgrasp faces --json`` lists them."""
        return [Face._from(f) for f in json.loads(self._native.faces_json())]

    def plan(
        self,
        mu: float = 0.36,
        top: int = 10,
        com: Optional[Sequence[float]] = None,
        position: str = "exact",
        contacts: str = "optimized",
        backend: str = "auto",
        inset: float = 0.05,
        search: str = "auto",
        finger_radius: float = 0.0,
        optimize: str = "epsilon",
        rank_by: Optional[str] = None,
        cone_frame: str = "face",
        time_limit: Optional[float] = 3.0,
        approximate: str = "auto",
        grasps: Optional[int] = None,
        grasp_distance: float = 0.02,
    ) -> Plan:
        """Plans grasps like ``quadgrasp plan``: finds the best face sets (``search``: "auto", an
        exact "best-first" search with bounded memory, or "exhaustive" screening of every set), places
        and verifies contacts on the best. ``optimize``: what the optimised grasp maximises ("epsilon"
        or "capacity", what a force-controlled hand holds); ``rank_by``: a metric name to order the
        grasps by, largest first. ``time_limit``: seconds the search may take before it returns the
        best sets found so far (``counts["search"]["exact"]`` is then False), ``None`` for the exact
        answer however long (the CLI's ``--budget`` / ``--exact``). ``approximate``: "auto" (dense or
        curved meshes of more than 150 planar faces are planned on approximate faces, every grasp
        certified on the mesh's own triangles), "on" or "off". ``grasps=K``: K distinct verified grasps over as many of the best
        face sets as they need, most robust first by ``rank_by`` (default "epsilon"; also "min_mu",
        "margin", "quality" or any metric), no two whose contacts all lie within ``grasp_distance``
        of the diagonal of each other (``plan --grasps K``); fewer where fewer exist, as
        ``plan.distinct`` says. Options and defaults are the CLI's."""
        return Plan(
            self._native.plan_json(
                float(mu),
                _count(top, "top"),
                _vec3(com, "com"),
                position,
                contacts,
                backend,
                float(inset),
                search,
                float(finger_radius),
                optimize,
                rank_by,
                cone_frame,
                None if time_limit is None else float(time_limit),
                approximate,
                None if grasps is None else _count(grasps, "grasps"),
                float(grasp_distance),
            )
        )

    def screen(
        self,
        mu: float = 0.36,
        backend: str = "auto",
        position: str = "exact",
        phase: str = "both",
        top: int = 5,
    ) -> Screen:
        """Runs the screening phases like ``quadgrasp screen``: the Table 1 counts, timings and the
        ``top`` best face sets."""
        return Screen(self._native.screen_json(float(mu), backend, position, phase, _count(top, "top")))


def load(path: PathLike, repair: bool = False) -> Object:
    """Loads a mesh file (OBJ, STL, OFF or PLY); ``ValueError`` for a bad mesh. ``repair``: a surface
    that is not one closed solid (a hole, crossing triangles, ...) is taken as it stands, the CLI's
    ``--repair``: contacts on its triangles only, the mass properties of the surface itself or of its
    convex hull."""
    return Object._wrap(_native.load(os.fspath(path), bool(repair)))


def evaluate(
    obj: Object,
    points: Any,
    normals: Any = None,
    forces: Any = None,
    mu: float = 0.36,
    com: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """Scores four given contacts (points (4, 3), optional normals and forces) like
    ``quadgrasp evaluate``: metrics, force closure, and Q of their face set; returns its JSON."""
    text = obj._native.evaluate_json(
        _points(points, "points"), _points(normals, "normals"), _points(forces, "forces"), float(mu), _vec3(com, "com")
    )
    return json.loads(text)
