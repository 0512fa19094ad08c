"""Graded shell: meshes, presets, foundation springs, stiffness rescaling without recompiling."""

from __future__ import annotations

from pathlib import Path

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
    load_tissue_presets,
    shell_mesh,
    tissue_preset,
    tissue_preset_names,
    tissue_spec,
)


def _compile(cfg: TissueConfig) -> mujoco.MjModel:
    spec = tissue_spec(cfg)
    apply_physics_options(spec, cfg)
    return spec.compile()


def test_graded_axis_matches_recipe() -> None:
    x = graded_axis_m(tissue_preset("reference"))  # the earlier 15 x 15 graded grid
    assert len(x) == 15
    assert x[0] == pytest.approx(-0.030) and x[-1] == pytest.approx(0.030)
    cells = np.diff(x)
    assert np.allclose(cells[3:11], 0.0025)
    assert np.allclose(cells[12] / cells[11], 1.7) and np.allclose(cells[13] / cells[12], 1.7)
    x = graded_axis_m(TissueConfig())  # the rings: fine block +-5 mm, rings at +-11, +-19, +-30
    np.testing.assert_allclose(x[5:], [0, 0.0025, 0.005, 0.011, 0.0191, 0.030], atol=2e-4)
    np.testing.assert_allclose(x, -x[::-1], atol=1e-15)


def test_presets_named_and_default_first() -> None:
    assert tissue_preset_names()[:1] == ("default",)
    assert {"reference", "shell_2mm"} <= set(tissue_preset_names())
    assert tissue_preset("default") == TissueConfig()
    assert tissue_preset("reference", young_pa=3e5).young_pa == 3e5
    shell = shell_mesh(tissue_preset("shell_2mm"))
    assert len(shell.points_m) == 31 * 31 and np.allclose(np.diff(np.unique(shell.points_m)), 2e-3)
    with pytest.raises(InvalidSimOption, match="reference") as err:
        tissue_preset("fast")
    assert err.value.value == "fast"


def test_preset_file_with_an_unknown_field(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_text("[x]\nyoung = 3e5\n[y]\nsolimp = [0.9, 0.95, 0.001]\n")
    with pytest.raises(InvalidSimOption, match="young_pa") as err:
        load_tissue_presets(path)
    assert err.value.value == "young"
    path.write_text("[y]\nsolimp = [0.9, 0.95, 0.001]\n")
    assert load_tissue_presets(path) == {"y": {"solimp": (0.9, 0.95, 0.001)}}


@pytest.mark.parametrize("preset", ["default", "reference", "shell_2mm"])
def test_meshes_tile_the_patch(preset: str) -> None:
    cfg = tissue_preset(preset)
    mesh = shell_mesh(cfg)
    p, tri = mesh.points_m, mesh.elements
    e1, e2 = p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    signed = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    side = 2 * cfg.half_width_m
    assert np.all(signed > 0)  # counter-clockwise: the normal is +z
    assert signed.sum() == pytest.approx(side**2, rel=1e-12)  # no gap, no overlap
    assert mesh.area_m2.sum() == pytest.approx(side**2, rel=1e-12)
    # Every edge is shared by two triangles except the border's, which are all pinned.
    edges, counts = np.unique(
        np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), 1), axis=0, return_counts=True
    )
    assert set(counts.tolist()) <= {1, 2}
    assert set(np.unique(edges[counts == 1])) == set(mesh.pinned.tolist())
    assert np.allclose(np.abs(p[mesh.pinned]).max(axis=1), cfg.half_width_m)
    assert np.allclose(p[mesh.centre], 0.0)


def test_rings_have_fewer_vertices_and_the_same_fine_zone() -> None:
    rings, grid = shell_mesh(TissueConfig()), shell_mesh(tissue_preset("reference"))
    assert (len(rings.points_m), len(rings.pinned)) == (73, 16)  # 5 x 5 block + 3 rings of 16
    assert (len(grid.points_m), len(grid.pinned)) == (225, 56)
    block = np.abs(rings.points_m).max(axis=1) <= 0.005 + 1e-12
    assert block.sum() == 25
    assert np.allclose(
        rings.area_m2[block & (np.abs(rings.points_m).max(axis=1) < 0.004)], 0.0025**2
    )


@pytest.mark.parametrize("preset, free", [("default", 57), ("reference", 169)])
def test_compile_options_and_foundation_springs(preset: str, free: int) -> None:
    cfg = tissue_preset(preset)
    m = _compile(cfg)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert m.opt.solver == mujoco.mjtSolver.mjSOL_CG
    assert m.opt.timestep == 0.005 and m.opt.iterations >= 50
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE
    h = TissueHandle(m, cfg)
    assert m.nv == 3 * free  # border pinned, 3 dof per free vertex
    # Springs sum to k_area x the free area (the patch less what the border vertices carry).
    mesh = shell_mesh(cfg)
    free_area = mesh.area_m2.sum() - mesh.area_m2[mesh.pinned].sum()
    assert m.jnt_stiffness[h.joint_ids].sum() / 3 == pytest.approx(
        cfg.foundation_n_per_m3 * free_area, rel=1e-9
    )
    if preset == "reference":  # the grid's tributary areas: the inner 13 x 13 square
        x = graded_axis_m(cfg)
        inner = (x[-2] + (x[-1] - x[-2]) / 2) * 2
        assert free_area == pytest.approx(inner**2, rel=1e-12)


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
        ("mesh", "hex"),
        ("coarse_cells", 0),  # the rings need at least the border ring
        ("fine_half_width_m", 0.030),  # all fine needs coarse_cells 0 (a grid)
        ("foundation_n_per_m3", float("inf")),  # a press read 0 N
        ("elastic_damping_s", float("inf")),
        ("solimp", (0.5, 0.99, float("nan"))),
        ("solimp", (0.99, 0.5, 0.0005)),  # dmin above dmax
    ],
)
def test_invalid_tissue_config(field: str, value: object) -> None:
    with pytest.raises(InvalidSimOption) as err:
        TissueConfig(**{field: value})
    assert err.value.option == field and err.value.value == value


def test_handle_of_another_config_is_refused() -> None:
    m = _compile(TissueConfig())
    with pytest.raises(InvalidSimOption, match="225 vertices"):
        TissueHandle(m, tissue_preset("reference"))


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


@pytest.mark.parametrize("preset", ["default", "reference"])
def test_placed_at_a_pose(preset: str) -> None:
    cfg = tissue_preset(preset)
    c, s = np.cos(np.pi / 8), np.sin(np.pi / 8)  # 45 deg about x
    spec = tissue_spec(cfg, pos_m=(0.01, 0.02, -0.1), quat_wxyz=(c, s, 0.0, 0.0))
    apply_physics_options(spec, cfg)
    m = spec.compile()
    h = TissueHandle(m, cfg)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(h.normal_w(d), [0.0, -np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)
    np.testing.assert_allclose(
        h.rest_vertices_w(d)[h.centre_vertex], [0.01, 0.02, -0.1], atol=1e-12
    )
    np.testing.assert_allclose(h.rest_vertices_w(d), h.vertices_w(d), atol=1e-9)
    with pytest.raises(InvalidSimOption, match="quat_wxyz"):
        tissue_spec(cfg, quat_wxyz=(1.0, 1.0, 0.0, 0.0))
