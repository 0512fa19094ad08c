"""Shafts collide in MuJoCo: endoscope-instrument and instrument-instrument contacts appear in
the simulation reading, while the tool force still counts tip-tissue contacts only."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robot.kinematics.clearance import PAIRS, shaft_clearance
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkConfig, RcmIkSolver
from robot.sim.guards import warning_counts
from robot.sim.scene import build_scene, qpos_from_pinocchio
from robot.sim.simulation import Simulation


@pytest.fixture(scope="module")
def scene():
    return build_scene()


def _posed(scene, sol) -> Simulation:
    sim = Simulation(scene=scene)
    sim.data.qpos[:] = qpos_from_pinocchio(scene.model, load_model().model, sol.q)
    mujoco.mj_forward(sim.model, sim.data)
    return sim


def test_home_has_no_shaft_contact(scene) -> None:
    sim = Simulation(scene=scene)
    sim.step(20)
    r = sim.reading()
    assert r.shaft_contacts == ()
    assert not warning_counts(sim.data)


def test_crossed_shafts_are_reported_with_their_pair(scene) -> None:
    robot = load_model()
    ik = RcmIkSolver(robot, RcmIkConfig(min_shaft_clearance_m=None))
    z = scene.config.tissue_centre_w_m[2] + 0.02  # 20 mm above the tissue: no tip contact
    # The tips swapped and level: the distal sections cross each other in front of the lens.
    sol = ik.solve([0.03, 0.0, z], [-0.03, 0.0, z], [0, 0, -1], 0.015)
    gaps = shaft_clearance(robot, sol.q)
    sim = _posed(scene, sol)
    r = sim.reading()
    pairs = {c.pair for c in r.shaft_contacts}
    assert pairs and pairs <= set(PAIRS)
    for pair in pairs:  # every pair in contact in MuJoCo overlaps in the capsule model too
        assert gaps.as_dict()[pair] < 0
    assert all(c.distance_m < 0 and np.isfinite(c.force_n) for c in r.shaft_contacts)
    assert all(t.contact.n_contacts == 0 and t.contact.force_n == 0 for t in r.tools.values())


def test_driving_one_instrument_into_the_other_is_resisted_without_warnings(scene) -> None:
    ik = RcmIkSolver(load_model())  # the default solver does not reject collisions
    home = scene.config.home
    sim = Simulation(scene=scene)
    deepest = 0.0
    for k in range(220):  # ramp the right tip across the left one, level with it
        x = home.tip_right_w[0] - 0.04 * min(k / 150, 1.0)
        sol = ik.solve(home.tip_left_w, (x, 0.004, home.tip_left_w[2]), (0, 0, -1), 0.01)
        sim.set_solution(sol)
        sim.step()
        r = sim.reading()
        deepest = min([deepest, *(c.distance_m for c in r.shaft_contacts)])
    assert {c.pair for c in r.shaft_contacts} == {"left_right"}
    assert sum(c.force_n for c in r.shaft_contacts) > 10.0  # the shafts push back
    assert -0.005 < deepest < 0  # they touch and stop each other, they do not pass through
    assert not warning_counts(sim.data)
