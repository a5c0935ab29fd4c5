"""Open3D interop, and the example script on a shared recording."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import graspeval
from conftest import BOX_SCENE, REPO, realdata

o3d = pytest.importorskip("open3d")


def test_from_open3d_reads_points_and_normals():
    pts = np.random.default_rng(2).uniform(-0.1, 0.1, size=(500, 3)) + [0, 0, 1]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    c = graspeval.from_open3d(pcd)
    np.testing.assert_array_equal(c.points, pts)
    assert c.normals is None
    pcd.normals = o3d.utility.Vector3dVector(np.tile([0.0, 0.0, -1.0], (500, 1)))
    c2 = graspeval.from_open3d(pcd, viewpoint=[0, 0, 0])
    np.testing.assert_array_equal(c2.normals[:, 2], -1.0)
    assert c2.viewpoint == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="pcd"):
        graspeval.from_open3d(pts)


def test_to_open3d_cloud_mesh_and_grippers(box_evaluator):
    c = graspeval.read_cloud(BOX_SCENE)
    pcd = graspeval.to_open3d(c)
    assert len(pcd.points) == len(c) and pcd.has_normals()
    cube = graspeval.read_mesh(realdata("meshes/pcl_cube.ply"))
    mesh = graspeval.to_open3d(cube)
    assert len(mesh.triangles) == 12
    r = box_evaluator.rank(num_samples=300, top_k=3, seed=10)
    grippers = graspeval.to_open3d(r, max_count=3)
    assert len(grippers) == len(r) == 3
    boxes = r.gripper_boxes(3)
    for m, g, X in zip(grippers, boxes, r.poses):
        assert len(m.triangles) == 12 * len(g["boxes"])
        # The gripper surrounds its TCP: the pose's origin lies within its bounds.
        lo, hi = m.get_min_bound(), m.get_max_bound()
        assert np.all(X[:3, 3] > lo) and np.all(X[:3, 3] < hi)


def test_example_ranks_a_shared_recording(tmp_path):
    pcd = realdata("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd")
    env = dict(os.environ)
    r = subprocess.run([sys.executable, os.path.join(REPO, "examples", "python", "open3d_rank.py"), pcd,
                        "-o", str(tmp_path), "--num-samples", "800", "--threads", "2"],
                       capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "grasps.json") as f:
        doc = json.load(f)
    assert doc["grasps"] and all(g["status"] == "ok" for g in doc["grasps"])
    objects = o3d.io.read_point_cloud(str(tmp_path / "objects.ply"))
    grippers = o3d.io.read_triangle_mesh(str(tmp_path / "grippers.ply"))
    assert len(objects.points) > 1000 and len(grippers.triangles) > 0
    # The table is gone: the objects' points all stand off the dominant plane.
    _, inliers = objects.segment_plane(0.005, 3, 500)
    assert len(inliers) < 0.5 * len(objects.points)
    # Each best grasp's observed contacts lie on the objects Open3D kept (the
    # others on the surface the shape completion added behind them).
    tree = o3d.geometry.KDTreeFlann(objects)
    observed = [c for g in doc["grasps"] for c in g["contacts"] if c["observed"]]
    assert observed
    for c in observed:
        _, _, d2 = tree.search_knn_vector_3d(np.array(c["position"]), 1)
        assert d2[0] < 0.01 ** 2
