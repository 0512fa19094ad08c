"""Robot-view data from the real loop: scripted masters on the protocol, per-instrument rows."""

import dataclasses
import os

import numpy as np
import pytest

from perception.data.dataset import load_dataset
from perception.data.robot_generation import generate_robot_dataset
from perception.data.robot_plan import (
    ROBOT_PROTOCOLS,
    ProtocolController,
    RobotProtocol,
    robot_sequence_plan,
)
from perception.errors import DatasetWriteError, UnknownChoice
from teleop.dataset_runner import run_sequence
from teleop.scenarios.scenario import load_scenario


@pytest.fixture(scope="module")
def robot_set(tmp_path_factory):
    root = tmp_path_factory.mktemp("robot")
    res = generate_robot_dataset(
        root, run_sequence, sequences=1, seed=0, protocol="tiny", tools="right", progress=False
    )
    return root, res


def test_rows_per_instrument_with_pixels_visibility_and_depth(robot_set):
    root, res = robot_set
    ds = load_dataset(root)
    assert len(ds) == res.frames > 20
    left = [r for r in ds.records if r.tool == "left"]
    right = [r for r in ds.records if r.tool == "right"]
    assert len(left) == len(right) and [r.t_s for r in left] == [r.t_s for r in right]
    assert np.allclose(np.diff([r.t_s for r in right]), 1 / 6.0, atol=0.0051)  # 6 Hz, on 5 ms steps
    assert max(r.force_n for r in left) == 0.0  # the parked instrument never touches
    f = np.array([r.force_n for r in right])
    assert f.max() > 0.8 and f[0] == 0.0 and f[-1] < 0.05  # hover, press, unload
    d = np.array([r.depth_m for r in right])
    assert d[0] < 0 and d[f > 0.5].min() > 0.001  # pressed: over 1 mm into the shell
    for r in ds.records:
        assert r.has_tip and r.tip_visible and 0 <= r.tip_u_px < 128 and 0 <= r.tip_v_px < 128
        assert r.view == "endoscope" and r.sequence_id == "rob0000"
    a, b = ds.image_path(0), ds.image_path(1)  # one frame, two rows: the same file
    assert os.path.samefile(a, b) or np.array_equal(ds.image(0), ds.image(1))
    meta = ds.manifest["meta"]
    assert meta["scene"] == "robot" and meta["regime"] == "specimen" and meta["tools"] == "right"
    info = meta["sequence_info"]["rob0000"]
    assert info["tools"] == ["right"] and info["young_pa"] == 2.85e5
    assert info["distortion_k"][0] < 0  # the lens is drawn per sequence (barrel)


def test_either_instrument_presses_the_same_tissue(robot_set, tmp_path):
    """The shell's fine zone sits under the pressing instrument, so the left one's force per
    depth is the right one's (pressing the left start on the site's fine zone read ~3x)."""
    root, _ = robot_set
    # the left start hovers 5 mm higher than the right: a longer settle lets it reach its level
    slower = dataclasses.replace(ROBOT_PROTOCOLS["tiny"], settle_s=4.0)
    generate_robot_dataset(
        tmp_path, run_sequence, sequences=1, seed=0, protocol=slower, tools="left", progress=False
    )

    def stiffness_n_per_m(ds, tool):
        rows = [r for r in ds.records if r.tool == tool and r.force_n > 0.5]
        assert len(rows) > 5
        return np.median([r.force_n / r.depth_m for r in rows])

    left, right = load_dataset(tmp_path), load_dataset(root)
    assert stiffness_n_per_m(left, "left") == pytest.approx(
        stiffness_n_per_m(right, "right"), rel=0.15
    )
    start = load_scenario("indentation").start
    info = left.manifest["meta"]["sequence_info"]["rob0000"]
    assert info["tissue_centre_xy_m"] == list(start.tip_left_m[:2])
    assert right.manifest["meta"]["sequence_info"]["rob0000"]["tissue_centre_xy_m"] == list(
        start.tip_right_m[:2]
    )


def test_resume_is_a_no_op_and_other_options_are_refused(robot_set):
    root, res = robot_set
    again = generate_robot_dataset(
        root, run_sequence, sequences=1, seed=0, protocol="tiny", tools="right", progress=False
    )
    assert again.sequences_generated == 0 and again.frames == res.frames
    with pytest.raises(DatasetWriteError, match="another seed"):
        generate_robot_dataset(root, run_sequence, 1, seed=1, protocol="tiny", tools="right")
    with pytest.raises(UnknownChoice, match="either"):
        generate_robot_dataset(root, run_sequence, 1, protocol="tiny", tools="third")


def test_roi_estimates_per_instrument_on_a_robot_frame(robot_set, trained):
    from perception.runtime.estimator import ForceEstimator
    from perception.runtime.roi import TipView

    root, _ = robot_set
    ds = load_dataset(root)
    est = ForceEstimator.from_checkpoint(trained.checkpoint_path, backend="torch", threads=1)
    k = len(ds) // 2 - (len(ds) // 2) % 2  # a left row; the right row is next
    tips = {
        r.tool: TipView(r.tip_u_px, r.tip_v_px, r.tip_visible, r.tip_px_per_m)
        for r in ds.records[k : k + 2]
    }
    out = est.estimate_tips(ds.image(k), tips, ds.records[k].t_s)
    assert set(out) == {"left", "right"}
    assert all(np.isfinite(e.force_n) for e in out.values())


def test_plan_is_deterministic_and_covers_every_bin():
    p = ROBOT_PROTOCOLS["paper"]
    plans = [robot_sequence_plan(3, k, p) for k in range(4)]
    assert plans[0] == robot_sequence_plan(3, 0, p)
    assert [pl.tools for pl in plans] == [("left",), ("right",)] * 2  # "either" alternates
    assert robot_sequence_plan(3, 0, p, "both").tools == ("left", "right")
    for pl in plans:
        assert sorted(int(f // (p.force_max_n / p.levels)) for f in pl.levels_n) == list(range(5))
        assert 0.005 <= pl.camera_depth_m <= 0.015 and pl.view_dir[2] < -0.97
    with pytest.raises(DatasetWriteError, match="levels"):
        RobotProtocol(levels=0)


def test_controller_presses_toward_the_level_and_unloads():
    p = ROBOT_PROTOCOLS["tiny"]
    plan = robot_sequence_plan(0, 0, p)._replace(levels_n=(1.0, 0.5), traction_level=0)
    c = ProtocolController(plan, p, dead_zone=0.08)
    assert c.command(0.0, 0.0) == (0.0, 0.0, 0.0) and c.phase == "hover"
    c.command(p.hover_s + 0.005, 0.0)  # hover ends
    z = c.command(p.hover_s + 0.01, 0.0)[2]
    assert c.phase == "settle" and z < -0.08  # pressing, past the dead zone
    assert c.command(p.hover_s + 0.02, 1.5)[2] > 0  # above the level: back off
    t = p.hover_s + 0.02
    while c.phase != "unload" and t < 30:
        t += 0.01
        c.command(t, 1.0)  # on the first level: settles, holds, drags, goes on
    assert c.done and c.command(t + 0.01, 0.5)[2] > 0  # lifts off


def test_cli_robot_scene_records_through_the_loop(tmp_path, capsys):
    """`silsim dataset --scene robot` hands perception the loop's runner; perception's own
    entry point without a runner is a clear error."""
    import argparse
    import csv
    import json

    from perception.data import cli as perception_cli
    from teleop.cli import main as silsim

    out = tmp_path / "r"
    argv = ["dataset", "--out", str(out), "--scene", "robot", "--sequences", "1"]
    assert silsim([*argv, "--protocol", "tiny", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["sequences"] == 1 and result["frames"] > 0
    with open(out / "labels.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["tool"] for r in rows} == {"left", "right"} and len(rows) == result["frames"]
    args = argparse.Namespace(scene="robot", out=str(tmp_path / "x"), protocol="tiny", size=None)
    with pytest.raises(DatasetWriteError, match="teleoperation loop"):
        perception_cli.main(args)
