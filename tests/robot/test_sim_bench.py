"""Bench indentation scene: force-depth soundness (against the 2 mm reference shell),
determinism, no warnings, traction; `silsim bench sim --compare`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robot.errors import InvalidSimOption
from robot.sim.bench_scene import BenchConfig, BenchScene
from robot.sim.force_depth import (
    ForceDepthCurve,
    indentation_sweep,
    reference_curve,
    save_reference_curve,
)
from robot.sim.guards import warning_counts
from robot.sim.tissue import tissue_preset

ROOT = Path(__file__).resolve().parents[2]


def _indent(scene: BenchScene, depth_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Load to depth_m and unload; (depth_m, force_n, depth_cmd_m) rows for each phase."""
    scene.set_target(depth_m=depth_m)
    load = scene.run_until_settled()
    scene.set_target(depth_m=-scene.config.clearance_m)
    unload = scene.run_until_settled()
    rows = lambda ss: np.array([(s.depth_m, s.force_n, s.depth_cmd_m) for s in ss])  # noqa: E731
    return rows(load), rows(unload)


@pytest.fixture(scope="module", params=["default", "reference"])
def indentation(request) -> tuple[np.ndarray, np.ndarray, BenchScene]:
    """The sweep on the robot scene's tissue ("default") and the bench scene's ("reference")."""
    scene = BenchScene(BenchConfig(tissue=tissue_preset(request.param), size_px=32))
    load, unload = _indent(scene, 0.0108)
    return load, unload, scene


def test_force_rises_monotonically_to_5n(indentation) -> None:
    load, _, _ = indentation
    ramping = np.r_[True, np.diff(load[:, 2]) > 0]  # while the command still moves
    force = load[ramping, 1]
    assert force[0] == 0.0
    assert force.max() >= 5.0
    assert np.diff(force).min() >= 0.0, "force must not drop while the tool goes deeper"
    # Smooth: no jump bigger than 1 % of the range from one 5 ms step to the next.
    assert np.abs(np.diff(force)).max() <= 0.01 * force.max()


def test_load_unload_agree_within_2_percent(indentation) -> None:
    load, unload, _ = indentation
    u = unload[::-1]
    assert np.all(np.diff(u[:, 0]) >= 0.0)  # np.interp needs increasing depths
    f_unload = np.interp(load[:, 0], u[:, 0], u[:, 1])
    sel = load[:, 1] >= 0.5
    rel = np.abs(f_unload[sel] - load[sel, 1]) / load[sel, 1]
    assert rel.max() <= 0.02
    assert np.abs(f_unload - load[:, 1]).max() <= 0.02 * load[:, 1].max()


def test_no_warning_in_scripted_run(indentation) -> None:
    *_, scene = indentation
    assert scene.time_s >= 10.0
    assert warning_counts(scene.data) == {}


def test_force_depth_within_3_percent_of_the_2mm_shell(indentation) -> None:
    load, _, scene = indentation
    # The bound for the default; the reference grid is 4.5 % off at 0.5 N (its onset).
    limit = 0.03 if scene.config.tissue == tissue_preset("default") else 0.05
    order = np.argsort(load[:, 0], kind="stable")
    curve = ForceDepthCurve(load[order, 0], load[order, 1])
    ref = reference_curve()
    assert curve.deviation_from(ref, 0.5, 5.0) <= limit
    # Spot checks on the stored curve itself (the 2 mm shell: ~0.5 N at 1.75 mm, 5 N at 9.45).
    np.testing.assert_allclose(ref.depth_at(np.array([0.5, 5.0])), [0.00175, 0.00945], atol=1e-4)


def test_curve_needs_the_reference_range() -> None:
    ref = reference_curve()
    shallow = ForceDepthCurve(np.array([0.0, 0.004]), np.array([0.0, 1.4]))
    with pytest.raises(InvalidSimOption, match="curve depth"):
        shallow.deviation_from(ref)
    with pytest.raises(InvalidSimOption, match="reference curve"):
        ref.deviation_from(shallow, 3.0, 5.0)


@pytest.mark.slow
def test_the_2mm_shell_gives_the_stored_curve_and_the_default_tracks_it(tmp_path: Path) -> None:
    """~40-80 s: the reference shell swept live (nv 2525) against the committed curve."""
    with BenchScene(BenchConfig(tissue=tissue_preset("shell_2mm"), size_px=16)) as scene:
        live = indentation_sweep(scene, 0.0108)
    stored = reference_curve()
    assert live.load.deviation_from(stored, 0.1, 5.0) <= 0.005
    assert live.hysteresis() <= 0.02
    save_reference_curve(live.load, tmp_path / "c.json", "shell_2mm")
    assert reference_curve(tmp_path / "c.json").deviation_from(stored, 0.1, 5.0) <= 0.005
    with BenchScene(BenchConfig(tissue=tissue_preset("default"), size_px=16)) as scene:
        default = indentation_sweep(scene, 0.0108)
    assert default.deviation_from(live.load) <= 0.03 and default.hysteresis() <= 0.02


def _cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "teleop.cli", "bench", "sim", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )


def test_bench_compare_json() -> None:
    out = _cli("--compare", "reference", "--seconds", "1.5", "--json")
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    new, ref = res["presets"]["default"], res["presets"]["reference"]
    assert ref["nv"] - new["nv"] == 3 * (169 - 57)  # the same robot, 112 fewer free vertices
    # The same script drives both: the tool touches the tissue on (nearly) the same steps.
    assert new["contact_steps"] > 50 and abs(new["contact_steps"] - ref["contact_steps"]) <= 5
    for f in (new, ref):
        assert 0 < f["contact_step"]["cpu_ms"] and 0 < f["contact_step_checked"]["wall_ms"]
        assert f["warnings"] == {} and f["max_force_right_n"] > 0.1
    assert new["solver_iterations"] < ref["solver_iterations"]  # deterministic, not a timing
    for key in ("ratio_contact_step_cpu", "ratio_contact_step_wall", "ratio_free_step_cpu"):
        assert res[key] > 0


@pytest.mark.parametrize(
    "args, word",
    [
        (["--compare", "default"], "compare"),
        (["--physics", "fast"], "physics"),
        (["--compare", "nope"], "compare"),
    ],
)
def test_bench_compare_bad_input(args: list[str], word: str) -> None:
    out = _cli(*args, "--seconds", "0.5", timeout=120)
    assert out.returncode == 2 and word in out.stderr and "Traceback" not in out.stderr


def test_same_seed_same_trace_bit_for_bit() -> None:
    traces = []
    for _ in range(2):
        scene = BenchScene(BenchConfig(texture_seed=7))
        scene.set_target(depth_m=0.004)
        samples = scene.step(500)
        traces.append(np.array([[s.t_s, s.depth_m, s.force_n, *s.force_w_n] for s in samples]))
    assert traces[0][-1, 2] > 0.5
    assert np.array_equal(traces[0], traces[1])


def test_hold_force_and_traction() -> None:
    scene = BenchScene()
    scene.hold_force(2.0)
    scene.run_until_settled(tol_n=0.02)
    assert abs(scene.contact_force().force_n - 2.0) < 0.05
    scene.set_target(traction_m=0.002)
    scene.run_until_settled(tol_n=0.05)
    f = scene.contact_force()
    assert abs(f.force_n - 2.0) < 0.1
    assert scene.traction_m == pytest.approx(0.002, abs=3e-4)
    assert f.tangential_n > 0.02
    assert f.normal_n > 0  # the tissue pushes the tool back up
    assert f.n_contacts >= 1


def test_rendering_does_not_change_the_trace() -> None:
    traces = []
    for render in (False, True):
        scene = BenchScene(BenchConfig(size_px=64))
        scene.set_target(depth_m=0.003)
        rows = []
        for _ in range(300):
            s = scene.step()[0]
            rows.append([s.t_s, s.depth_m, s.force_n])
            if render and scene.frame_due():
                scene.render("frontal")
        scene.close()
        traces.append(np.array(rows))
    assert traces[0][-1, 2] > 0.2 and np.array_equal(traces[0], traces[1])
