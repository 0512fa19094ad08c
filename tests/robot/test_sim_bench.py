"""Bench indentation scene: force-depth soundness, determinism, no warnings, traction."""

from __future__ import annotations

import numpy as np
import pytest

from robot.sim.bench_scene import BenchConfig, BenchScene
from robot.sim.guards import warning_counts


def _indent(scene: BenchScene, depth_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Load to depth_m and unload; (depth_m, force_n, depth_cmd_m) rows for each phase."""
    scene.set_target(depth_m=depth_m)
    load = scene.run_until_settled()
    scene.set_target(depth_m=-scene.config.clearance_m)
    unload = scene.run_until_settled()
    rows = lambda ss: np.array([(s.depth_m, s.force_n, s.depth_cmd_m) for s in ss])  # noqa: E731
    return rows(load), rows(unload)


@pytest.fixture(scope="module")
def indentation() -> tuple[np.ndarray, np.ndarray, BenchScene]:
    scene = BenchScene(BenchConfig())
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
