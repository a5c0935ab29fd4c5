"""The same input and seed rank the same from Python and from the command line."""

import os

import numpy as np
import pytest

import graspeval
from conftest import BOX_SCENE, read_json, realdata, run_cli


def _compare(py_result, cli_doc):
    assert len(py_result.grasps) == len(cli_doc["grasps"]) > 0
    np.testing.assert_array_equal(py_result.poses, np.array([g["pose"] for g in cli_doc["grasps"]]))
    np.testing.assert_array_equal(py_result.scores, [g["score"] for g in cli_doc["grasps"]])
    # Every key of every grasp, exactly.
    assert py_result.grasps == cli_doc["grasps"]
    py_summary, cli_summary = dict(py_result.summary), dict(cli_doc["summary"])
    for s in (py_summary, cli_summary):
        s.pop("timings_s")
    assert py_summary == cli_summary


@pytest.mark.parametrize("path, samples, seed, threads, cli_extra, prepare, evaluator", [
    (BOX_SCENE, 300, 1, 1, [], {}, {}),
    (BOX_SCENE, 300, 3, 2, ["--complete", "none", "--inferred", "reject", "--friction-coefficient", "0.8",
                            "--min-separation-m", "0.03"],
     {"completion": "none"}, {"inferred": "reject", "friction_coefficient": 0.8}),
    ("clouds/objects/gpd_krylon.pcd", 250, 7, 2, [], {}, {}),
    # A single view with completed objects: grasps on their hidden sides must hold
    # with 0.6 of the friction (0.8 by default puts another grasp in the top 10).
    ("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd", 300, 7, 2, ["--inferred-friction-factor", "0.6"],
     {}, {"inferred_friction_factor": 0.6}),
    # The box scene hides 13% of its points from its viewpoint: fused below 0.13,
    # else a single view (completed).
    (BOX_SCENE, 300, 3, 2, ["--max-occluded-fraction", "0.1"], {"max_occluded_fraction": 0.1}, {}),
    ("clouds/objects/pcl_bun0.pcd", 2000, 1, 2, [], {}, {}),   # fused: outward normals, approaches all round
])
def test_rank_same_as_cli(tmp_path, path, samples, seed, threads, cli_extra, prepare, evaluator):
    ranking = {"min_separation_m": 0.03} if "--min-separation-m" in cli_extra else {}
    if not os.path.isabs(path):
        path = realdata(path)
    out = tmp_path / "cli.json"
    run_cli("rank", "--cloud", path, "--gripper", "franka_panda", "--num-samples", samples, "--seed", seed,
            "--top", 10, "--threads", threads, "--mass-kg", 0.4, "-o", out, *cli_extra)
    scene = graspeval.prepare_scene(path, seed=seed, threads=threads, **prepare)
    r = graspeval.Evaluator(scene, "franka_panda", mass_kg=0.4, **evaluator).rank(
        num_samples=samples, top_k=10, seed=seed, threads=threads, **ranking)
    _compare(r, read_json(out))


def test_rank_same_as_cli_on_a_recording(tmp_path):
    pcd = realdata("clouds/objects/pcl_milk_color.pcd")
    out = tmp_path / "cli.json"
    run_cli("rank", "--cloud", pcd, "--gripper", "robotiq_2f85", "--num-samples", 300, "--top", 0,
            "--keep-rejected", "--threads", 2, "-o", out)
    scene = graspeval.prepare_scene(graspeval.read_cloud(pcd), threads=2)
    r = graspeval.Evaluator(scene, "robotiq_2f85").rank(num_samples=300, top_k=0, threads=2, keep_rejected=True)
    doc = read_json(out)
    doc["summary"]["input"] = r.summary["input"]   # a file name there, a Cloud here
    _compare(r, doc)


def test_evaluate_same_as_cli(tmp_path):
    ranked, out = tmp_path / "ranked.json", tmp_path / "evaluated.json"
    run_cli("rank", "--cloud", BOX_SCENE, "--gripper", "franka_panda", "--num-samples", 200, "--top", 6,
            "--keep-rejected", "-o", ranked)
    run_cli("evaluate", "--cloud", BOX_SCENE, "--gripper", "franka_panda", "--grasps", ranked, "-o", out)
    doc = read_json(out)
    # The poses as the CLI evaluated them (its JSON reader re-orthonormalises
    # rotations, which may move the last bits).
    poses = np.array([g["pose"] for g in doc["grasps"]])
    np.testing.assert_allclose(poses, [g["pose"] for g in read_json(ranked)["grasps"]], atol=1e-12)
    r = graspeval.Evaluator(graspeval.prepare_scene(BOX_SCENE), "franka_panda").evaluate(poses)
    assert len(r) == len(poses) > 6   # every given pose, rejected ones too
    _compare(r, doc)


def test_multi_finger_hand_ranks_and_evaluates_as_the_cli(tmp_path):
    """A three-finger hand from Python: one contact per finger, the command line's ranking."""
    path = realdata("clouds/objects/gpd_krylon.pcd")
    out, evaluated = tmp_path / "hand.json", tmp_path / "hand_evaluated.json"
    run_cli("rank", "--cloud", path, "--gripper", "robotiq_3f_wide", "--num-samples", 300, "--top", 5,
            "--threads", 2, "-o", out)
    hand = graspeval.Gripper("robotiq_3f_wide")
    assert hand.is_multi_finger and hand.num_fingers == len(hand.fingertips) == 3
    ev = graspeval.Evaluator(graspeval.prepare_scene(path, threads=2), hand)
    r = ev.rank(num_samples=300, top_k=5, threads=2)
    _compare(r, read_json(out))
    assert all(len(g["contacts"]) == 3 for g in r.grasps)
    assert r.gripper.name == "robotiq_3f_wide"
    # evaluate() of the ranked poses gives the command line's evaluate document.
    run_cli("evaluate", "--cloud", path, "--gripper", "robotiq_3f_wide", "--grasps", out, "--threads", 2,
            "-o", evaluated)
    e = ev.evaluate(r.poses, threads=2)
    assert [g["status"] for g in e.grasps] == [g["status"] for g in read_json(evaluated)["grasps"]]
    np.testing.assert_array_equal(e.scores, [g["score"] for g in read_json(evaluated)["grasps"]])
    # Parallel-jaw-only views of a hand are errors that say so.
    with pytest.raises(ValueError, match="max_opening_m: needs a parallel-jaw gripper"):
        hand.max_opening_m
    with pytest.raises(ValueError, match="graspnet_array: needs a parallel-jaw gripper"):
        r.graspnet_array()
