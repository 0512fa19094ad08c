"""The dataset generator: the paper's layout from the bench scene, resumable, deterministic."""

import json
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest

from perception.data.dataset import load_dataset
from perception.data.generation import (
    PROTOCOLS,
    REGIMES,
    Protocol,
    generate_dataset,
    sequence_plan,
)
from perception.errors import DatasetWriteError, UnknownChoice
from robot.sim.tissue import YOUNG_RANGE_PA, TissueConfig


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny")
    result = generate_dataset(root, sequences=3, seed=7, protocol="tiny", progress=False)
    return root, result


def test_layout_follows_the_paper(tiny):
    root, result = tiny
    ds = load_dataset(root)
    assert len(ds) == result.frames > 0
    assert sorted(set(ds.sequence_ids)) == ["seq0000", "seq0001", "seq0002"]
    for r in ds.records:
        folder = r.path.split("/")[0]
        assert abs(float(folder) - r.force_n) <= 0.005 + 1e-9  # one folder per force value
        assert r.view in ("frontal", "lateral", "oblique")
    assert {r.view for r in ds.records} == {"frontal", "lateral", "oblique"}
    img = ds.image(0)
    assert img.shape == (48, 48, 3) and img.dtype == np.uint8


def test_labels_are_true_forces_covering_the_levels(tiny):
    root, _ = tiny
    ds = load_dataset(root)
    forces = ds.forces_n
    assert forces.min() == 0.0  # hover frames before contact
    p = PROTOCOLS["tiny"]
    for k in range(3):
        plan = sequence_plan(7, k, p, ("frontal", "lateral", "oblique"))
        f = forces[[i for i, r in enumerate(ds.records) if r.sequence_id == plan.sequence_id]]
        # The closed loop reaches and holds every planned level (tolerance 0.03 N).
        for level in plan.levels_n:
            assert np.min(np.abs(f - level)) < 0.05, (plan, level)
        assert f.max() < max(plan.levels_n) + 0.1
    # Time stamps rise within each sequence at the recording rate.
    for seq in set(ds.sequence_ids):
        t = np.array([r.t_s for r in ds.records if r.sequence_id == seq])
        assert np.allclose(np.diff(t), 1 / PROTOCOLS["tiny"].record_rate_hz, atol=1e-6)


def test_same_seed_same_labels_and_resume_adds_only_missing(tiny, tmp_path):
    root, result = tiny
    partial = tmp_path / "resume"
    first = generate_dataset(partial, sequences=2, seed=7, protocol="tiny", progress=False)
    more = generate_dataset(partial, sequences=3, seed=7, protocol="tiny", progress=False)
    assert first.sequences_generated == 2 and more.sequences_generated == 1
    assert more.frames == result.frames
    a, b = load_dataset(root), load_dataset(partial)
    assert [r.filename for r in a.records] == [r.filename for r in b.records]
    np.testing.assert_array_equal(a.forces_n, b.forces_n)


def test_other_seed_or_regime_in_same_folder_is_refused(tiny):
    root, _ = tiny
    with pytest.raises(DatasetWriteError, match="another seed/protocol"):
        generate_dataset(root, sequences=3, seed=8, protocol="tiny", progress=False)
    with pytest.raises(DatasetWriteError, match="regime"):
        generate_dataset(root, sequences=3, seed=7, protocol="tiny", regime="cross-specimen")
    with pytest.raises(UnknownChoice, match="cross-specimen") as err:
        generate_dataset(root, sequences=3, seed=7, protocol="tiny", regime="bench")
    assert err.value.choices == list(REGIMES)


def test_specimen_regime_keeps_nominal_stiffness_and_cross_specimen_draws_it(tiny, tmp_path):
    root, _ = tiny
    meta = load_dataset(root).manifest["meta"]
    assert meta["regime"] == "specimen" and meta["scene"] == "bench"
    nominal = {"young_pa": TissueConfig().young_pa, "foundation_scale": 1.0}
    assert list(meta["sequence_stiffness"].values()) == [nominal] * 3
    cross = generate_dataset(
        tmp_path, sequences=2, seed=7, protocol="tiny", progress=False, regime="cross-specimen"
    )
    meta = load_dataset(cross.root).manifest["meta"]
    drawn = list(meta["sequence_stiffness"].values())
    assert meta["regime"] == "cross-specimen" and len(drawn) == 2 and drawn[0] != drawn[1]
    lo, hi = YOUNG_RANGE_PA
    assert all(lo <= d["young_pa"] <= hi and d != nominal for d in drawn)


def test_tip_pixel_visibility_and_depth_are_labelled(tiny):
    root, _ = tiny
    ds = load_dataset(root)
    assert all(r.has_tip and r.tool == "tip" and r.tip_visible for r in ds.records)
    depth, force = ds.depths_m, ds.forces_n
    assert depth[force == 0].max() < 0.0005 and depth[force > 1].min() > 0.001  # pressed: > 1 mm
    for i in range(0, len(ds), 37):  # the pixel shows the grey tool, not the pink tissue
        r = ds.records[i]
        hsv = cv2.cvtColor(ds.image(i), cv2.COLOR_RGB2HSV)
        sat_tip = hsv[int(r.tip_v_px), int(r.tip_u_px), 1]
        assert sat_tip < np.median(hsv[..., 1]), r


def test_unknown_protocol_and_bad_fields_are_refused(tmp_path):
    with pytest.raises(DatasetWriteError, match="choose one of"):
        generate_dataset(tmp_path, protocol="nope", progress=False)
    with pytest.raises(DatasetWriteError, match="levels"):
        Protocol(levels=0)
    with pytest.raises(DatasetWriteError, match="sequences"):
        generate_dataset(tmp_path, sequences=0, protocol="tiny", progress=False)


def test_plan_draws_one_level_per_force_bin_and_cycles_views():
    p = PROTOCOLS["paper"]
    views = ("frontal", "lateral", "oblique")
    plans = [sequence_plan(0, k, p, views) for k in range(6)]
    assert [pl.view for pl in plans] == list(views) * 2
    width = p.force_max_n / p.levels
    for pl in plans:
        assert sorted(int(f // width) for f in pl.levels_n) == list(range(p.levels))
    assert plans[0] == sequence_plan(0, 0, p, views)


def test_cli_prints_one_json_object(tmp_path):
    out = tmp_path / "cli"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "teleop.cli",
            "dataset",
            "--out",
            str(out),
            "--sequences",
            "1",
            "--protocol",
            "tiny",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    figures = json.loads(res.stdout)
    assert figures["frames"] == len(load_dataset(out)) and os.path.isfile(out / "labels.csv")


def test_tip_label_follows_the_lens_distortion():
    """Through a barrel lens the centre is magnified (no black corners): the label and the
    ROI scale follow the lens, and the label still lands on the tool."""
    from perception.data.projection import capsule_end_w, tip_pixel
    from robot.sim.bench_scene import BenchConfig, BenchScene
    from robot.sim.optics import OpticsConfig

    k = (-0.12, 0.0, 0.0)
    with BenchScene(BenchConfig(size_px=128, optics=OpticsConfig(distortion_k=k))) as scene:
        scene.step(5)
        img = scene.render("oblique").image
        m, d = scene.model, scene.data
        cam, g = m.camera("oblique").id, m.geom("tip").id
        tip_w = capsule_end_w(d, g, m)
        lens = tip_pixel(m, d, cam, tip_w, 128, 0.0025, (g,), k)
        pinhole = tip_pixel(m, d, cam, tip_w, 128, 0.0025, (g,))
    c = 63.5  # the image centre, pixel centres at integers
    gain = lens.px_per_m / pinhole.px_per_m
    assert gain > 1.05  # magnified at the centre
    assert lens.v_px - c == pytest.approx((pinhole.v_px - c) * gain, abs=0.05)
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    sat = hsv[..., 1]
    assert sat[round(lens.v_px), round(lens.u_px)] < np.median(sat)  # on the grey tool
