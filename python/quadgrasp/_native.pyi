"""Type stubs of the compiled module (python/src/lib.rs); use the typed API of ``quadgrasp``."""

from typing import List, Optional, Sequence, Tuple

import numpy as np

_Vec3 = Tuple[float, float, float]

class NativeObject:
    @property
    def name(self) -> str: ...
    @property
    def vertices(self) -> np.ndarray: ...
    @property
    def triangles(self) -> np.ndarray: ...
    @property
    def center_of_mass(self) -> np.ndarray: ...
    @property
    def volume(self) -> float: ...
    @property
    def repaired(self) -> bool: ...
    @property
    def face_count(self) -> int: ...
    def faces_json(self) -> str: ...
    def plan_json(
        self,
        mu: float,
        top: int,
        com: Optional[_Vec3],
        position: str,
        contacts: str,
        backend: str,
        inset: float,
        search: str = "auto",
        finger_radius: float = 0.0,
        optimize: str = "epsilon",
        rank_by: Optional[str] = None,
        cone_frame: str = "face",
        time_limit: Optional[float] = 3.0,
        approximate: str = "auto",
        grasps: Optional[int] = None,
        grasp_distance: float = 0.02,
    ) -> str: ...
    def screen_json(self, mu: float, backend: str, position: str, phase: str, top: int) -> str: ...
    def evaluate_json(
        self,
        points: Sequence[Sequence[float]],
        normals: Optional[Sequence[Sequence[float]]],
        forces: Optional[Sequence[Sequence[float]]],
        mu: float,
        com: Optional[_Vec3],
    ) -> str: ...

def load(path: str, repair: bool = False) -> NativeObject: ...
def from_arrays(vertices: np.ndarray, triangles: np.ndarray, name: str, repair: bool = False) -> NativeObject: ...
def plan_record(
    key: str,
    path: Optional[str],
    object: Optional[NativeObject],
    mu: float,
    top: int,
    com: Optional[_Vec3],
    position: str,
    contacts: str,
    backend: str,
    inset: float,
    time_limit: Optional[float] = 3.0,
    approximate: str = "auto",
    repair: bool = False,
    grasps: Optional[int] = None,
    grasp_distance: float = 0.02,
    rank_by: Optional[str] = None,
) -> str: ...
def check_plan_options(position: str, contacts: str) -> None: ...
def expand_inputs(args: List[str]) -> List[str]: ...
def error_record(key: str, message: str) -> str: ...
def shard_contains(key: str, shard: str) -> bool: ...
