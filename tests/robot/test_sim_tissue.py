"""Graded shell: geometry, foundation springs, stiffness rescaling without recompiling."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robot.errors import InvalidSimOption
from robot.sim.guards import warning_counts
from robot.sim.texture import mucosa_texture
from robot.sim.tissue import (
    TissueConfig,
    TissueHandle,
    apply_physics_options,
    graded_axis_m,
    tissue_spec,
)


def _compile(cfg: TissueConfig) -> mujoco.MjModel:
    spec = tissue_spec(cfg)
    apply_physics_options(spec, cfg)
    return spec.compile()


def test_graded_axis_matches_recipe() -> None:
    x = graded_axis_m(TissueConfig())
    assert len(x) == 15
    assert x[0] == pytest.approx(-0.030) and x[-1] == pytest.approx(0.030)
    cells = np.diff(x)
    assert np.allclose(cells[3:11], 0.0025)
    assert np.allclose(cells[12] / cells[11], 1.7) and np.allclose(cells[13] / cells[12], 1.7)


def test_compile_options_and_foundation_springs() -> None:
    cfg = TissueConfig()
    m = _compile(cfg)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert m.opt.solver == mujoco.mjtSolver.mjSOL_CG
    assert m.opt.timestep == 0.005 and m.opt.iterations >= 50
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE
    h = TissueHandle(m, cfg)
    assert m.nv == 3 * 13 * 13  # border pinned, 3 dof per free vertex
    # Springs sum to k_area x the free area (the inner 13 x 13 vertices' tributary areas).
    x = graded_axis_m(cfg)
    inner = (x[-2] + (x[-1] - x[-2]) / 2) * 2
    assert m.jnt_stiffness[h.joint_ids].sum() / 3 == pytest.approx(
        cfg.foundation_n_per_m3 * inner**2, rel=1e-9
    )


def test_compile_and_step_without_warnings() -> None:
    cfg = TissueConfig()
    m = _compile(cfg)
    TissueHandle(m, cfg)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, 200)
    assert warning_counts(d) == {}
    assert np.all(np.isfinite(d.qpos))


def test_young_rescale_equals_recompile() -> None:
    cfg = TissueConfig()
    m = _compile(cfg)
    h = TissueHandle(m, cfg)
    h.set_stiffness(3.5e5, 1.2)
    ref_cfg = TissueConfig(young_pa=3.5e5)
    ref = _compile(ref_cfg)
    np.testing.assert_allclose(m.flex_stiffness, ref.flex_stiffness, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(m.flex_bending, ref.flex_bending, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(m.jnt_stiffness[h.joint_ids], 1.2 * h.nominal_stiffness_n_per_m)


@pytest.mark.parametrize("young, scale", [(1.0e5, 1.0), (5.0e5, 1.0), (2.85e5, 2.0)])
def test_stiffness_out_of_range(young: float, scale: float) -> None:
    cfg = TissueConfig()
    h = TissueHandle(_compile(cfg), cfg)
    with pytest.raises(InvalidSimOption, match="valid"):
        h.set_stiffness(young, scale)


@pytest.mark.parametrize(
    "field, value",
    [
        ("young_pa", 1e6),
        ("timestep_s", 0.01),
        ("iterations", 20),
        ("fine_cell_m", 0.003),
        ("solref", (0.02, 1.0)),
    ],
)
def test_invalid_tissue_config(field: str, value: object) -> None:
    with pytest.raises(InvalidSimOption) as err:
        TissueConfig(**{field: value})
    assert err.value.option == field and err.value.value == value


def test_texture_deterministic_and_mucosa_like() -> None:
    a, b, c = mucosa_texture(1), mucosa_texture(1), mucosa_texture(2)
    assert a.dtype == np.uint8 and a.shape == (512, 512, 3)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    r, g, bl = (a[..., i].astype(float).mean() for i in range(3))
    assert r > g and r > bl  # pink-red
    assert a.std() > 10  # not flat: noise and vessels
    assert (a[..., 0] < 140).mean() > 0.005  # dark-red vessels exist


def test_bad_texture_shape() -> None:
    with pytest.raises(InvalidSimOption, match="texture_rgb"):
        tissue_spec(TissueConfig(), texture_rgb=np.zeros((8, 8), np.uint8))


def test_unknown_tissue_name() -> None:
    cfg = TissueConfig()
    with pytest.raises(InvalidSimOption, match="tissue"):
        TissueHandle(_compile(cfg), cfg, name="nope")


def test_placed_at_a_pose() -> None:
    cfg = TissueConfig()
    c, s = np.cos(np.pi / 8), np.sin(np.pi / 8)  # 45 deg about x
    spec = tissue_spec(cfg, pos_m=(0.01, 0.02, -0.1), quat_wxyz=(c, s, 0.0, 0.0))
    apply_physics_options(spec, cfg)
    m = spec.compile()
    h = TissueHandle(m, cfg)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    np.testing.assert_allclose(h.normal_w(d), [0.0, -np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)
    np.testing.assert_allclose(
        h.rest_vertices_w(d)[h.centre_vertex], [0.01, 0.02, -0.1], atol=1e-12
    )
    with pytest.raises(InvalidSimOption, match="quat_wxyz"):
        tissue_spec(cfg, quat_wxyz=(1.0, 1.0, 0.0, 0.0))
