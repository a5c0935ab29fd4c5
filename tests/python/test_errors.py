"""Bad arguments raise ValueError naming the field (or the file)."""

import numpy as np
import pytest

import graspeval
from conftest import BOX_SCENE


@pytest.mark.parametrize("points, match", [
    (np.zeros((10, 2)), r"points: expected shape \(N, 3\), got \(10, 2\)"),
    (np.zeros(30), r"points: expected shape \(N, 3\), got \(30,\)"),
    (np.zeros((2, 10, 3)), r"points: expected shape"),
    (np.zeros((10, 3), dtype=np.complex128), r"points: expected a float array, got dtype complex128"),
    (np.array([["a", "b", "c"]]), r"points: expected a float array"),
    (np.zeros((4, 3), dtype=bool), r"points: expected a float array, got dtype bool"),
    ([[0, 0, None]], r"points: expected a float array, got dtype object"),
])
def test_cloud_rejects_bad_points(points, match):
    with pytest.raises(ValueError, match=match):
        graspeval.Cloud(points)


def test_cloud_rejects_nan_and_inf_naming_the_row():
    pts = np.zeros((5, 3))
    pts[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"points: row 3 is not finite.*organized"):
        graspeval.Cloud(pts)
    pts[3, 1] = np.inf
    with pytest.raises(ValueError, match=r"points: row 3 is not finite"):
        graspeval.Cloud(pts, width=5, height=1)
    nrm = np.zeros((5, 3))
    nrm[1, 0] = np.inf
    with pytest.raises(ValueError, match=r"normals: row 1"):
        graspeval.Cloud(np.zeros((5, 3)), normals=nrm)


def test_cloud_rejects_mismatched_normals_and_sizes():
    with pytest.raises(ValueError, match=r"normals: expected shape \(5, 3\), got \(4, 3\)"):
        graspeval.Cloud(np.zeros((5, 3)), normals=np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"width, height"):
        graspeval.Cloud(np.zeros((6, 3)), width=4, height=2)
    with pytest.raises(ValueError, match=r"width, height: give both"):
        graspeval.Cloud(np.zeros((6, 3)), width=6)
    with pytest.raises(ValueError, match=r"viewpoint: expected shape \(3\)"):
        graspeval.Cloud(np.zeros((6, 3)), viewpoint=[1, 2])
    with pytest.raises(ValueError, match=r"viewpoint: values must be finite"):
        graspeval.Cloud(np.zeros((6, 3)), viewpoint=[1, 2, np.nan])


def test_poses_are_checked(box_evaluator):
    with pytest.raises(ValueError, match=r"poses: expected shape \(N, 4, 4\), got \(2, 3, 4\)"):
        box_evaluator.evaluate(np.zeros((2, 3, 4)))
    bad = np.tile(np.eye(4), (3, 1, 1))
    bad[2, 0, 3] = np.nan
    with pytest.raises(ValueError, match=r"poses\[2\]: values must be finite"):
        box_evaluator.evaluate(bad)
    with pytest.raises(ValueError, match=r"poses: expected a float array"):
        box_evaluator.evaluate(np.zeros((1, 4, 4), dtype=np.complex64))
    with pytest.raises(ValueError, match="top_k"):
        box_evaluator.evaluate(np.eye(4), top_k=-1)
    with pytest.raises(ValueError, match="threads"):
        box_evaluator.rank(num_samples=10, threads=0)
    with pytest.raises(ValueError, match="num_samples"):
        box_evaluator.rank(num_samples=-1)
    # A sheared rotation is not an error but a status, as in the library.
    sheared = np.eye(4)
    sheared[0, 1] = 0.5
    assert box_evaluator.evaluate(sheared).statuses == ["invalid_pose"]


@pytest.mark.parametrize("options, match", [
    ({"mass_kg": -1.0}, "mass_kg"),
    ({"friction_coefficient": -0.5}, "friction_coefficient"),
    ({"contact_model": "sticky"}, "contact_model"),
    ({"gravity_mps2": [0, 1]}, "gravity_mps2"),
    ({"max_grip_force_n": -3.0}, "max_grip_force_n"),
    ({"cluster_tolerance_m": 0.0}, "cluster_tolerance_m"),
    ({"force_weight": 2.0}, "force_weight"),
    ({"inferred": "maybe"}, "inferred: must be one of ok, penalize, reject"),
    ({"inferred_score_factor": 1.5}, "inferred_score_factor"),
    ({"inferred_friction_factor": 0.0}, "inferred_friction_factor"),
])
def test_evaluator_options_are_validated(box_scene, options, match):
    with pytest.raises(ValueError, match=match):
        graspeval.Evaluator(box_scene, **options)


def test_unknown_options_are_named(box_scene, box_evaluator):
    with pytest.raises(ValueError, match="mass: not an option of Evaluator"):
        graspeval.Evaluator(box_scene, mass=0.3)
    with pytest.raises(ValueError, match="samples: not an option of Evaluator.rank"):
        box_evaluator.rank(samples=10)
    with pytest.raises(ValueError, match="thread: not an option of Evaluator.evaluate"):
        box_evaluator.evaluate(np.eye(4), thread=2)
    with pytest.raises(ValueError, match="tolerance: not an option of socp.Solver"):
        graspeval.socp.Solver(tolerance=1e-9)


def test_files_are_named(tmp_path):
    with pytest.raises(ValueError, match="/no/such/cloud.pcd"):
        graspeval.read_cloud("/no/such/cloud.pcd")
    garbage = tmp_path / "garbage.pcd"
    garbage.write_text("this is not a point cloud\n")
    with pytest.raises(ValueError, match=str(garbage)):
        graspeval.prepare_scene(garbage)
    with pytest.raises(ValueError, match="path: expected a path"):
        graspeval.read_cloud(42)
    with pytest.raises(ValueError, match="/no/such/mesh.obj"):
        graspeval.read_mesh("/no/such/mesh.obj")
    with pytest.raises(ValueError, match="none.json"):
        graspeval.read_depth(BOX_SCENE, tmp_path / "none.json")


def test_score_input_is_strict():
    good = {"contact_model": "frictionless",
            "contacts": [{"position": [0, 0, 0], "inward_normal": [0, 0, 1]}]}
    graspeval.score(good)
    with pytest.raises(ValueError, match="poistion"):
        graspeval.score({**good, "contacts": [{"position": [0, 0, 0], "poistion": [0, 0, 0],
                                               "inward_normal": [0, 0, 1]}]})
    with pytest.raises(ValueError, match="contact_model"):
        graspeval.score({**good, "contact_model": "glue"})
    with pytest.raises(ValueError, match="friction_coefficient"):
        graspeval.score({**good, "contact_model": "point_friction"})
    with pytest.raises(ValueError, match="contacts.0..inward_normal"):
        graspeval.score({**good, "contacts": [{"position": [0, 0, 0], "inward_normal": [0, 0, 0]}]})
    with pytest.raises(ValueError, match="unsupported value of type"):
        graspeval.score({**good, "center": object()})
