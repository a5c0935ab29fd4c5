"""graspeval: which grasps will hold, and how hard the fingers must squeeze.

The Python face of the graspeval C++ library: the same readers, scene
preparation, evaluator and scores as the ``graspeval`` command-line tool, with
numpy arrays in and out. SI units (metres, newtons, kilograms, radians); every
vector is in the cloud frame {B}; grasp poses are X_BG, 4 x 4, with the gripper
frame {G} at the TCP between the pads, z = approach, y = closing.

    import graspeval
    scene = graspeval.prepare_scene("scene.pcd")          # normals, plane, collision scene
    ev = graspeval.Evaluator(scene, "franka_panda", mass_kg=0.4)
    result = ev.rank(num_samples=500, top_k=10, seed=1, threads=2)
    for g in result.grasps:                               # the CLI's JSON keys
        print(g["rank"], g["score"], g["width_m"])
    result.poses                                          # (K, 4, 4)

Readers: read_cloud, read_depth, read_mesh. Types: Cloud, Mesh, Gripper,
PreparedScene, Evaluator, Result. Contacts alone: score(). The conic solver:
graspeval.socp.Solver. Interop: from_open3d / to_open3d (Open3D),
read_graspnet / write_graspnet (graspnetAPI .npy arrays). Batches on a Dask
cluster: graspeval.distributed.rank_batch (imported on its own, it needs Dask).

Bad arguments raise ValueError naming the field. The C++ work runs without the
GIL, so Python threads can rank at the same time.
"""

import os as _os

from ._graspeval import (  # noqa: F401
    Cloud,
    Evaluator,
    Gripper,
    Mesh,
    PreparedScene,
    Result,
    __version__,
    gripper_presets,
    read_cloud,
    read_depth,
    read_mesh,
    read_npy,
    score,
    write_npy,
)
from . import _graspeval
from . import socp  # noqa: F401
from ._open3d import from_open3d, to_open3d  # noqa: F401
from .graspnet import GraspNetGrasps, read_graspnet, write_graspnet  # noqa: F401

_MESH_EXTENSIONS = (".obj", ".stl")


def prepare_scene(source, **options):
    """Prepares a scene for the Evaluator (the library's pipeline::PrepareScene,
    exactly what ``graspeval rank`` does after reading its input).

    source: a Cloud, a Mesh, an (N, 3) array of points, or a file path (.obj and
        .stl are read as meshes, anything else as a cloud; a .ply mesh: pass
        read_mesh(path)).
    viewpoint: sensor position (3,) in {B}, metres. Default: the cloud's (a PCD's
        VIEWPOINT), else the origin. It must lie outside the points' bounding box.
    detect_plane: look for a support plane (never on meshes).
    plane_ransac_distance_m: RANSAC inlier distance (> 0).
    plane_min_inlier_fraction: a plane is the support only when it holds at least
        this fraction of the points and the rest stand on its sensor side, [0, 1].
    plane_min_normal_agreement: ... and when at least this share of its inliers
        have normals within 25 degrees of its own (a flat table, not a band
        through a curved object), [0, 1].
    plane_band_m: points within this height of the plane are table (>= 0).
    correct_silhouettes: turn silhouette normals across the view ray on single views.
    mesh_sample_points: surface samples of a mesh (>= 10).
    completion: shape completion of each object on single views, "auto" (a
        fitted cylinder, box or sphere when one is accepted, else a mirror
        checked against what the sensor saw, or without a support plane the
        hidden side of the points' convex hull), "primitive", "symmetry",
        "hull" or "none".
        Completed points follow the sensor's in scene.cloud (scene.observed False).
    cluster_tolerance_m: object clusters for the completion (> 0).
    max_completed_extent_m: larger clusters are not completed (> 0).
    threads: threads of the normal, silhouette and completion passes (the result does not depend on it).
    snap_normals_to_primitives: observed points on an accepted primitive take
        its normal (estimated normals blend two faces at a box's edges).
    max_occluded_fraction: an unorganized cloud whose viewpoint lies outside its
        bounds is a single view unless more than this share of its points lies
        behind others as seen from the viewpoint (then it is fused: outward
        normals, no completion, approaches all round; scene.fused), [0, 1].
    seed: RANSAC, completion and mesh sampling.

    Every option defaults to the C++ default (pipeline::PrepareOptions); an
    unknown keyword raises ValueError naming it. Normals are estimated when the cloud has none (image-space windows on
    organized clouds, kNN otherwise), pointing out of the object. Returns a
    PreparedScene. Raises ValueError naming the bad field or file.
    """
    read_s = 0.0
    label = None
    if isinstance(source, (str, bytes, _os.PathLike)):
        import time
        path = _os.fsdecode(source)
        label = path
        t = time.perf_counter()
        source = read_mesh(path) if path.lower().endswith(_MESH_EXTENSIONS) else read_cloud(path)
        read_s = time.perf_counter() - t
    elif not isinstance(source, (Cloud, Mesh)):
        source = Cloud(source)
    if label is None:
        label = repr(source)
    return _graspeval._prepare_scene(source, label, read_s, **options)


__all__ = [
    "Cloud", "Mesh", "Gripper", "PreparedScene", "Evaluator", "Result", "GraspNetGrasps",
    "read_cloud", "read_depth", "read_mesh", "prepare_scene", "score", "gripper_presets",
    "from_open3d", "to_open3d", "read_graspnet", "write_graspnet", "read_npy", "write_npy",
    "socp", "__version__",
]
