# Type stubs of the graspeval package (the compiled part and the Python helpers).
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import socp as socp

__version__: str

PathLike = Union[str, os.PathLike]
ArrayLike = npt.ArrayLike

class Cloud:
    def __init__(self, points: ArrayLike, normals: Optional[ArrayLike] = ..., width: Optional[int] = ...,
                 height: Optional[int] = ..., viewpoint: Optional[ArrayLike] = ...) -> None: ...
    @property
    def points(self) -> np.ndarray: ...
    @property
    def normals(self) -> Optional[np.ndarray]: ...
    @property
    def curvature(self) -> Optional[np.ndarray]: ...
    @property
    def width(self) -> Optional[int]: ...
    @property
    def height(self) -> Optional[int]: ...
    @property
    def viewpoint(self) -> Optional[List[float]]: ...
    @property
    def organized(self) -> bool: ...
    def __len__(self) -> int: ...

class Mesh:
    def __init__(self, vertices: ArrayLike, triangles: ArrayLike) -> None: ...
    @property
    def vertices(self) -> np.ndarray: ...
    @property
    def triangles(self) -> np.ndarray: ...

class Gripper:
    def __init__(self, spec: Union[str, os.PathLike, Dict[str, Any], "Gripper"]) -> None: ...
    name: str
    max_opening_m: float
    min_opening_m: float
    pad_width_m: float
    pad_height_m: float
    pad_center_z_m: float
    fingertip_depth_m: float
    is_multi_finger: bool
    num_fingers: int
    fingertips: List[Dict[str, Any]]

class PreparedScene:
    cloud: Cloud
    support_plane: Optional[Dict[str, Any]]
    viewpoint: List[float]
    single_view: bool
    fused: bool
    occluded_fraction: float
    normals_reoriented: bool
    from_mesh: bool
    normals_estimated: bool
    num_points: int
    silhouette_corrected: int
    label: str
    timings: Dict[str, float]
    observed: np.ndarray
    num_inferred: int
    completion: Dict[str, Any]

class Result:
    grasps: List[Dict[str, Any]]
    summary: Dict[str, Any]
    poses: np.ndarray
    scores: np.ndarray
    widths: np.ndarray
    ranks: np.ndarray
    objects: np.ndarray
    candidate_indices: np.ndarray
    statuses: List[str]
    gripper: Gripper
    def to_json(self, indent: int = ...) -> str: ...
    def graspnet_array(self) -> np.ndarray: ...
    def gripper_boxes(self, max_count: int = ...) -> List[Dict[str, Any]]: ...
    def write_ply(self, path: PathLike, max_count: int = ...) -> None: ...
    def write_png(self, path: PathLike, max_count: int = ...) -> None: ...
    def __len__(self) -> int: ...

class Evaluator:
    def __init__(self, scene: PreparedScene, gripper: Union[str, os.PathLike, Dict[str, Any], Gripper] = ..., *,
                 contact_model: str = ..., friction_coefficient: float = ...,
                 torsional_friction_coefficient_m: float = ..., mass_kg: float = ...,
                 gravity_mps2: Optional[ArrayLike] = ..., max_grip_force_n: Optional[float] = ...,
                 compute_force_closure: bool = ..., cluster_tolerance_m: float = ...,
                 force_weight: float = ..., inferred: str = ...,
                 inferred_score_factor: float = ..., inferred_friction_factor: float = ...) -> None: ...
    def rank(self, num_samples: int = 500, top_k: int = 10, seed: int = 1, threads: int = 1,
             keep_rejected: bool = False, min_separation_m: float = ...,
             min_separation_rad: float = ..., screen_approaches: bool = True) -> Result: ...
    def evaluate(self, poses: ArrayLike, top_k: Optional[int] = None, threads: int = 1,
                 keep_rejected: bool = False) -> Result: ...
    gravity_mps2: List[float]
    max_grip_force_n: float
    num_objects: int
    gripper: Gripper
    scene: PreparedScene

class GraspNetGrasps:
    array: np.ndarray
    poses: np.ndarray
    scores: np.ndarray
    widths: np.ndarray
    heights: np.ndarray
    depths: np.ndarray
    object_ids: np.ndarray
    def __len__(self) -> int: ...

def read_cloud(path: PathLike) -> Cloud: ...
def read_depth(png: PathLike, intrinsics_json: PathLike) -> Cloud: ...
def read_mesh(path: PathLike) -> Mesh: ...
def prepare_scene(source: Union[Cloud, Mesh, ArrayLike, PathLike], *, viewpoint: Optional[ArrayLike] = ...,
                  detect_plane: bool = ..., plane_ransac_distance_m: float = ...,
                  plane_min_inlier_fraction: float = ..., plane_band_m: float = ...,
                  correct_silhouettes: bool = ..., mesh_sample_points: int = ..., seed: int = ...,
                  completion: str = ..., cluster_tolerance_m: float = ..., max_completed_extent_m: float = ...,
                  threads: int = ..., snap_normals_to_primitives: bool = ...) -> PreparedScene: ...
def score(contacts: Union[Dict[str, Any], PathLike]) -> Dict[str, Any]: ...
def gripper_presets() -> List[str]: ...
def read_npy(path: PathLike) -> np.ndarray: ...
def write_npy(path: PathLike, matrix: ArrayLike) -> None: ...
def from_open3d(pcd: Any, viewpoint: Optional[ArrayLike] = ...) -> Cloud: ...
def to_open3d(obj: Union[Cloud, Mesh, Result], max_count: int = ...) -> Any: ...
def read_graspnet(npy: PathLike, gripper: Union[str, Gripper] = ...) -> GraspNetGrasps: ...
def write_graspnet(npy: PathLike, result: Union[Result, ArrayLike], gripper: Optional[Union[str, Gripper]] = ...,
                   widths: Optional[ArrayLike] = ..., scores: Optional[ArrayLike] = ...,
                   object_ids: Optional[ArrayLike] = ...) -> None: ...
