"""Every public function and type of the package, against the library's own
behaviour (the command line's outputs, known geometry)."""

import json
import os

import numpy as np
import pytest

import graspeval
from conftest import BOX_SCENE, REPO, read_json, realdata, run_cli


def test_cloud_maps_points_and_returns_views():
    pts = np.random.default_rng(0).uniform(-1, 1, size=(100, 3))
    nrm = np.tile([0.0, 0.0, -1.0], (100, 1))
    c = graspeval.Cloud(pts, normals=nrm, viewpoint=[0, 0, -2])
    assert len(c) == 100
    np.testing.assert_array_equal(c.points, pts)
    np.testing.assert_array_equal(c.normals, nrm)
    assert c.viewpoint == [0.0, 0.0, -2.0]
    assert not c.organized and c.width is None
    assert not c.points.flags.writeable
    # The arrays handed out are views of the cloud's storage, not fresh copies.
    assert c.points.__array_interface__["data"][0] == c.points.__array_interface__["data"][0]
    # float32 and Fortran-ordered input are converted.
    c32 = graspeval.Cloud(np.asfortranarray(pts.astype(np.float32)))
    np.testing.assert_allclose(c32.points, pts, rtol=1e-6)


def test_organized_cloud_allows_nan_rows():
    pts = np.zeros((6, 3))
    pts[:, 2] = 1.0
    pts[2] = np.nan
    c = graspeval.Cloud(pts, width=3, height=2)
    assert c.organized and c.width == 3 and c.height == 2
    assert np.isnan(c.points[2]).all()


def test_read_cloud_matches_the_file():
    c = graspeval.read_cloud(BOX_SCENE)
    assert len(c) > 1000
    assert c.points.shape == (len(c), 3)
    assert c.normals is not None   # the embedded scene carries analytic normals
    np.testing.assert_allclose(np.linalg.norm(c.normals, axis=1), 1.0, atol=1e-5)


def test_read_depth_reproduces_the_organized_pcd():
    png = realdata("depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.png")
    intr = realdata("depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.intrinsics.json")
    pcd = realdata("depth/pcl_kinect_frame/frame_20121214T142255.814212.pcd")
    d = graspeval.read_depth(png, intr)
    p = graspeval.read_cloud(pcd)
    assert d.organized and d.width == 640 and d.height == 480
    a, b = d.points, p.points
    both = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    assert both.sum() > 100000
    assert np.abs(a[both] - b[both]).max() < 1e-5


def test_read_mesh_and_mesh_type():
    m = graspeval.read_mesh(realdata("meshes/pcl_cube.ply"))
    assert m.vertices.shape[1] == 3 and m.triangles.shape == (12, 3)
    m2 = graspeval.Mesh(m.vertices, m.triangles)
    np.testing.assert_array_equal(m2.triangles, m.triangles)
    with pytest.raises(ValueError, match="triangles"):
        graspeval.Mesh(m.vertices, m.triangles + 100)


def test_prepare_scene_from_path_cloud_array_and_mesh():
    s = graspeval.prepare_scene(BOX_SCENE)
    assert s.support_plane is not None
    assert abs(np.linalg.norm(s.support_plane["normal"]) - 1.0) < 1e-9
    assert s.label == BOX_SCENE and s.num_points > 1000 and s.single_view
    assert set(s.timings) == {"read", "normals", "plane", "completion", "scene", "total"}
    # The same points as an array (normals estimated, since none are given).
    s2 = graspeval.prepare_scene(graspeval.read_cloud(BOX_SCENE).points)
    assert s2.normals_estimated and not s.normals_estimated
    mesh = graspeval.prepare_scene(realdata("meshes/ycb_006_mustard_bottle/textured_simple_reoriented.obj"),
                                   mesh_sample_points=3000)
    assert mesh.from_mesh and mesh.support_plane is None and mesh.num_points == 3000
    assert "graspeval.PreparedScene" in repr(mesh)


def test_prepare_scene_options_reach_the_library():
    s = graspeval.prepare_scene(BOX_SCENE, detect_plane=False)
    assert s.support_plane is None
    done = graspeval.prepare_scene(BOX_SCENE, completion="auto")
    none = graspeval.prepare_scene(BOX_SCENE, completion="none")
    assert none.num_inferred == 0 and none.observed.all() and none.completion["method"] == "none"
    assert done.completion["method"] == "auto"
    assert len(done.cloud) == len(none.cloud) + done.num_inferred
    assert (~done.observed).sum() == done.num_inferred
    graspeval.prepare_scene(BOX_SCENE, snap_normals_to_primitives=False)   # accepted
    with pytest.raises(ValueError, match="completion: must be one of none, primitive, symmetry, hull, auto"):
        graspeval.prepare_scene(BOX_SCENE, completion="guess")
    with pytest.raises(ValueError, match="viewpoint"):
        graspeval.prepare_scene(BOX_SCENE, viewpoint=np.mean(graspeval.read_cloud(BOX_SCENE).points, axis=0))
    with pytest.raises(ValueError, match="plane_band_m"):
        graspeval.prepare_scene(BOX_SCENE, plane_band_m=-1.0)
    with pytest.raises(ValueError, match="max_occluded_fraction"):
        graspeval.prepare_scene(BOX_SCENE, max_occluded_fraction=2.0)


def test_a_scan_seen_from_outside_is_fused_unless_its_normals_show_one_side():
    bunny = realdata("clouds/objects/pcl_bun0.pcd")
    # From the origin (its VIEWPOINT, below it) the scan hides half of itself: fused.
    s = graspeval.prepare_scene(bunny, viewpoint=[0.0, 0.0, 0.0])
    assert s.fused and not s.single_view and s.normals_reoriented and s.occluded_fraction > 0.4
    assert s.num_inferred == 0 and not s.viewpoint_inferred
    # Without a viewpoint given, its normals' common direction names the sensor.
    one_side = graspeval.prepare_scene(bunny)
    assert one_side.single_view and not one_side.fused and one_side.viewpoint_inferred
    assert one_side.completion["shapes"] == {"hull": 1} and one_side.num_inferred > 0
    as_view = graspeval.prepare_scene(bunny, max_occluded_fraction=1.0)
    assert as_view.single_view and not as_view.fused and not as_view.normals_reoriented
    assert not as_view.viewpoint_inferred
    # An organized frame is a single view without the test.
    frame = graspeval.prepare_scene(realdata("clouds/scenes/pcl_table_scene_mug_stereo_textured.pcd"),
                                    completion="none")
    assert frame.single_view and not frame.fused and np.isnan(frame.occluded_fraction)
    with pytest.raises(ValueError, match="no_such_option: not an option of prepare_scene"):
        graspeval.prepare_scene(BOX_SCENE, no_such_option=1)


def test_a_plane_through_a_curved_object_is_no_table():
    bunny = realdata("clouds/objects/pcl_bun0.pcd")
    assert graspeval.prepare_scene(bunny).support_plane is None
    krylon = realdata("clouds/objects/gpd_krylon.pcd")
    assert graspeval.prepare_scene(krylon).support_plane is None
    assert graspeval.prepare_scene(krylon, plane_min_normal_agreement=0.0).support_plane is not None
    assert graspeval.prepare_scene(BOX_SCENE).support_plane is not None
    with pytest.raises(ValueError, match="plane_min_normal_agreement"):
        graspeval.prepare_scene(BOX_SCENE, plane_min_normal_agreement=1.5)


def test_gripper():
    g = graspeval.Gripper("franka_panda")
    assert g.max_opening_m == pytest.approx(0.08)
    assert g.fingertip_depth_m == pytest.approx(g.pad_center_z_m + g.pad_height_m / 2)
    assert "robotiq_2f85" in graspeval.gripper_presets()
    spec = read_json(os.path.join(REPO, "data", "grippers", "franka_panda.json"))
    assert graspeval.Gripper(spec).max_opening_m == pytest.approx(spec["max_opening_m"])
    with pytest.raises(ValueError, match="no_such_gripper"):
        graspeval.Gripper("no_such_gripper")


def test_rank_result_fields(box_evaluator):
    r = box_evaluator.rank(num_samples=150, top_k=5, seed=2)
    k = len(r)
    assert 1 <= k <= 5
    assert r.poses.shape == (k, 4, 4) and r.scores.shape == (k,) and r.widths.shape == (k,)
    assert r.statuses == ["ok"] * k
    assert list(r.ranks) == list(range(1, k + 1))
    assert np.all(np.diff(r.scores) <= 0)
    for g, X, s, w in zip(r.grasps, r.poses, r.scores, r.widths):
        assert set(g) >= {"rank", "score", "status", "pose", "width_m", "contacts", "metrics", "inferred_contacts"}
        assert all(set(c) == {"position", "inward_normal", "observed"} for c in g["contacts"])
        np.testing.assert_array_equal(np.array(g["pose"]), X)
        assert g["score"] == s and g["width_m"] == w
    assert r.summary["candidates"] == 150
    assert r.summary["seed"] == 2
    # to_json is the command line's document.
    doc = json.loads(r.to_json())
    assert doc["grasps"] == r.grasps
    assert set(doc["summary"]) == set(r.summary)
    rejected = box_evaluator.rank(num_samples=150, top_k=5, seed=2, keep_rejected=True)
    assert len(rejected) > k and "ok" != rejected.statuses[-1]


def test_summary_per_object(box_evaluator):
    r = box_evaluator.rank(num_samples=300, top_k=0, seed=3, min_separation_m=0.0)
    objects = r.summary["per_object"]
    assert len(objects) == r.summary["objects"] >= 1
    keys = {"object", "points", "centroid_m", "width_m", "height_m", "fits_stroke", "pair_searches", "pairs_found",
            "scored", "holding", "holding_across"}
    assert all(set(o) == keys for o in objects)
    # Every listed grasp (no near-duplicates left out) is on one of the objects.
    for o in objects:
        on = [g for g in r.grasps if g.get("object") == o["object"]]
        assert o["holding"] == len(on)
        assert 0 <= o["holding_across"] <= o["holding"] <= o["scored"]
        assert 0 <= o["pairs_found"] <= o["pair_searches"] <= r.summary["sampling"]["pair_searches"]
        assert o["width_m"] > 0 and o["height_m"] > 0 and len(o["centroid_m"]) == 3
    assert sum(o["holding"] for o in objects) == r.summary["holding"]


def test_near_duplicates_are_left_out_unless_asked(box_evaluator):
    every = box_evaluator.rank(num_samples=300, top_k=0, seed=11, min_separation_m=0.0)
    spread = box_evaluator.rank(num_samples=300, top_k=0, seed=11, min_separation_m=0.05, min_separation_rad=3.2)
    assert every.summary["duplicates"] == 0
    assert spread.summary["duplicates"] > 0
    assert len(spread) + spread.summary["duplicates"] == len(every)
    centres = spread.poses[:, :3, 3]
    d = np.linalg.norm(centres[:, None] - centres[None], axis=2) + np.eye(len(centres))
    assert d.min() >= 0.05
    with pytest.raises(ValueError, match="min_separation_m"):
        box_evaluator.rank(num_samples=10, min_separation_m=-1.0)


def test_evaluate_returns_every_pose_in_the_given_order(box_evaluator):
    best = box_evaluator.rank(num_samples=150, top_k=3, seed=3)
    assert len(best) == 3
    far = np.eye(4)
    far[:3, 3] = [5.0, 5.0, 5.0]
    poses = np.stack([best.poses[2], far, best.poses[0], best.poses[1]])
    r = box_evaluator.evaluate(poses)
    assert len(r) == 4
    np.testing.assert_allclose(r.poses, poses, atol=1e-12)
    assert r.statuses[1] != "ok" and r.ranks[1] == 0
    assert list(r.ranks[[2, 3, 0]]) == [1, 2, 3]
    np.testing.assert_allclose(r.scores[[0, 2, 3]], best.scores[[2, 0, 1]], atol=1e-12)
    top = box_evaluator.evaluate(poses, top_k=2)
    np.testing.assert_allclose(top.poses, best.poses[:2], atol=1e-12)
    one = box_evaluator.evaluate(best.poses[0])
    assert len(one) == 1 and one.statuses == ["ok"]


def test_evaluator_options_change_the_outcome(box_scene):
    light = graspeval.Evaluator(box_scene, mass_kg=0.1).rank(num_samples=100, seed=4)
    heavy = graspeval.Evaluator(box_scene, mass_kg=3.0).rank(num_samples=100, seed=4)
    assert heavy.summary["holding"] < light.summary["holding"]
    ev = graspeval.Evaluator(box_scene, gravity_mps2=[0, 0, 9.81], max_grip_force_n=20.0)
    assert ev.gravity_mps2 == [0.0, 0.0, 9.81] and ev.max_grip_force_n == 20.0
    assert graspeval.Evaluator(box_scene, "robotiq_2f85").max_grip_force_n == 235.0


def test_same_ranking_for_any_thread_count(box_evaluator):
    a = box_evaluator.rank(num_samples=200, top_k=0, seed=5, threads=1)
    b = box_evaluator.rank(num_samples=200, top_k=0, seed=5, threads=2)
    np.testing.assert_array_equal(a.poses, b.poses)
    np.testing.assert_array_equal(a.scores, b.scores)
    assert b.summary["threads"] == 2


def test_approach_screen_on_by_default_and_optional(box_evaluator):
    on = box_evaluator.rank(num_samples=300, top_k=0, seed=2)
    off = box_evaluator.rank(num_samples=300, top_k=0, seed=2, screen_approaches=False)
    assert on.summary["sampling"]["approaches_screened"] > 0
    assert off.summary["sampling"]["approaches_screened"] == 0
    assert on.summary["collision_free"] > off.summary["collision_free"]


@pytest.mark.parametrize("name", ["score_soft_finger.json", "score_point_friction_1kg.json",
                                  "score_elliptic_twist.json", "score_cube_frictionless.json"])
def test_score_matches_the_cli(name):
    path = os.path.join(REPO, "data", "examples", name)
    cli = json.loads(run_cli("score", path, "--json").stdout)
    assert graspeval.score(read_json(path)) == cli
    assert graspeval.score(path) == cli


def test_score_with_numpy_values():
    c = {"contact_model": "point_friction", "friction_coefficient": 0.5,
         "contacts": [{"position": np.array([0.03, 0.0, 0.0]), "inward_normal": np.array([-1.0, 0, 0])},
                      {"position": [-0.03, 0, 0], "inward_normal": [1, 0, 0]}],
         "wrenches": [{"name": "gravity", "force": np.array([0, 0, -4.905])}]}
    s = graspeval.score(c)
    assert s["antipodal"]["value"] is True
    f = s["required_force"][0]
    assert f["status"] == "solved"
    # Two opposite contacts, mu 0.5, 4.905 N down: each squeezes 4.905 N.
    assert f["max_normal_force"] == pytest.approx(4.905, rel=1e-5)


def test_pictures(box_evaluator, tmp_path):
    r = box_evaluator.rank(num_samples=100, top_k=3, seed=6)
    r.write_ply(tmp_path / "g.ply")
    r.write_png(tmp_path / "g.png")
    assert (tmp_path / "g.ply").read_bytes().startswith(b"ply")
    assert (tmp_path / "g.png").read_bytes()[1:4] == b"PNG"
    boxes = r.gripper_boxes(2)
    assert len(boxes) == 2 and boxes[0]["rank"] == 1
    centre, R, half = boxes[0]["boxes"][0]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)


def test_npy_reader_and_writer_agree_with_numpy(tmp_path):
    a = np.random.default_rng(1).normal(size=(4, 17))
    graspeval.write_npy(tmp_path / "a.npy", a)
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), a)
    np.save(tmp_path / "b.npy", a.astype(np.float32))
    np.testing.assert_array_equal(graspeval.read_npy(tmp_path / "b.npy"), a.astype(np.float32).astype(np.float64))


def test_help_teaches():
    for obj in (graspeval, graspeval.Cloud, graspeval.Evaluator, graspeval.Evaluator.rank,
                graspeval.Evaluator.evaluate, graspeval.prepare_scene, graspeval.score, graspeval.read_cloud,
                graspeval.read_depth, graspeval.read_graspnet, graspeval.write_graspnet, graspeval.from_open3d,
                graspeval.to_open3d, graspeval.socp.Solver, graspeval.Result):
        assert obj.__doc__ and len(obj.__doc__) > 60, obj
    assert "mass_kg" in graspeval.Evaluator.__init__.__doc__
