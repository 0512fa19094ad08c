"""Named looks: the TOML presets load into TissueLook, the colour split keeps the texture, the
endoscope look leaves the lens light headroom and lights the bench views alike."""

from __future__ import annotations

import numpy as np
import pytest

from robot.errors import InvalidSimOption
from robot.sim import look as look_mod
from robot.sim.look import (
    TissueLook,
    light_attenuation,
    load_look,
    look_names,
    split_texture_colour,
)
from robot.sim.texture import mucosa_texture


def test_shipped_looks() -> None:
    assert look_names() == ["endoscope", "reference"]
    assert load_look("endoscope") == TissueLook()  # the dataclass defaults are the default look
    ref = load_look("reference")
    assert ref.surface == "flex" and ref.light_specular is None and not ref.colour_in_material
    assert light_attenuation(ref, 0.07) == (1.0, 0.0, 0.0)
    c, lin, q = light_attenuation(load_look("endoscope"), 0.07)
    assert lin == 0.0 and 1.0 / (c + q * 0.07**2) == pytest.approx(1.0)
    assert 1.0 / (c + q * 0.14**2) < 0.5  # twice as far: less than half as bright


def test_unknown_look_field_is_refused(tmp_path, monkeypatch) -> None:
    bad = tmp_path / "looks.toml"
    bad.write_text('[odd]\nsurface = "skin"\nglow = 1.0\n')
    monkeypatch.setattr(look_mod, "LOOKS_PATH", bad)
    look_mod._table.cache_clear()
    try:
        with pytest.raises(InvalidSimOption, match="glow"):
            load_look("odd")
    finally:
        look_mod._table.cache_clear()
    with pytest.raises(InvalidSimOption, match="working_distance_m"):
        light_attenuation(TissueLook(), 0.0)


def test_colour_split_keeps_the_texture() -> None:
    tex = mucosa_texture(2)
    flat, colour = split_texture_colour(tex)
    assert all(0.0 < c <= 1.0 for c in colour)
    back = flat.astype(float) * np.array(colour)
    ok = (tex < np.array(colour) * 255).all(axis=-1)  # the top 0.5 % are clipped by design
    assert ok.mean() > 0.98
    assert np.abs(back[ok] - tex[ok]).max() <= 1.0
    with pytest.raises(InvalidSimOption, match="shape"):
        split_texture_colour(tex[..., 0])


def test_endoscope_light_keeps_headroom_in_the_robot_view() -> None:
    # With headroom, a 10 % dimmer lens light darkens every tissue pixel; where the lit colour
    # clamps to 1 (the reference look, near the centre) nothing changes, and neither would
    # the shading of a dent.
    import mujoco

    from robot.sim.render import EndoscopeRenderer
    from robot.sim.scene import SceneConfig, build_scene
    from robot.sim.visual_metrics import near_point_mask, tissue_mask

    darker = {}
    for name in ("reference", "endoscope"):
        sc = build_scene(SceneConfig(look=load_look(name)))
        m = sc.model
        m.mat_specular[m.material(sc.tissue.name).id] = 0.0  # diffuse + ambient only
        d = mujoco.MjData(m)
        d.qpos[:] = sc.qpos_home
        mujoco.mj_forward(m, d)
        with EndoscopeRenderer(m, 128) as r:
            before = r.render(d, "endoscope").image.astype(int)
            tissue = tissue_mask(m, r.render_segmentation(d, "endoscope"))
            centre = np.array([0.0, 0.0, sc.config.tissue_centre_w_m[2]])
            tissue &= near_point_mask(r, d, "endoscope", centre, 0.010)  # where tools press
            m.light_diffuse[0] *= 0.9
            after = r.render(d, "endoscope").image.astype(int)
        darker[name] = float((after < before).all(axis=-1)[tissue].mean())  # every channel
    assert darker["endoscope"] > 0.99
    assert darker["reference"] < 0.5


def test_bench_views_are_exposed_alike() -> None:
    from robot.sim.bench_scene import VIEWS, BenchConfig, BenchScene

    means = {}
    for name in ("reference", "endoscope"):
        with BenchScene(BenchConfig(size_px=64, look=load_look(name))) as s:
            means[name] = [float(s.render(v).image[32:, :].mean()) for v in VIEWS]
    spread = {k: max(v) / min(v) for k, v in means.items()}
    assert spread["endoscope"] < spread["reference"]  # the grazing view is not left dark
