"""Deformable tissue: a graded full-dof elastic shell on per-vertex foundation springs.

A `flexcomp type="direct"` 2D shell with built-in `<elasticity>` (young 2.85e5 Pa, poisson
0.45, 3 mm thick) pinned at a +-30 mm border, on per-vertex foundation springs (joint
stiffness = k_area x the area each vertex covers, set after compiling). The default layout
(`mesh="rings"`, see robot.sim.shell_mesh) is a 5 x 5 block of 2.5 mm cells within +-5 mm of
the contact site and three square rings of 16 vertices at +-11, +-19 and +-30 mm: 57 free
vertices (nv 171). It tracks the 2 mm reference shell (`tissue_preset("shell_2mm")`) within
3 % over 0.5-5 N with a contact step ~2.5x cheaper than the earlier 15 x 15 grid (preset
"reference"); docs/physics.md has the profile and what was tried. Keep contacts within ~+-4 mm
of the fine zone's centre (the shell's local origin).

Presets (`tissue_preset(name)`, robot/sim/presets/tissue.toml): ``default`` (the above),
``reference`` (the 15 x 15 graded grid: 2.5 mm cells within +-10 mm growing x1.7; the
configuration before the rings) and ``shell_2mm`` (a uniform 31 x 31 grid of 2 mm cells: the
force-depth ground truth, ~10x slower).

Stiffness can change without recompiling: the foundation springs are `jnt_stiffness` and the
shell's elastic matrix `flex_stiffness` is linear in Young's modulus (poisson fixed), so both
are rescaled in place (`TissueHandle.set_stiffness`). Documented range: `YOUNG_RANGE_PA` and
`FOUNDATION_SCALE_RANGE`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, replace
from functools import cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from robot.errors import InvalidSimOption
from robot.sim.look import TissueLook, split_texture_colour
from robot.sim.shell_mesh import (
    MESH_LAYOUTS,
    ShellMesh,
    graded_axis,
    grid_mesh,
    rings_mesh,
    tributary_lengths,
)

__all__ = [
    "FOUNDATION_SCALE_RANGE",
    "HIDDEN_FLEX_GROUP",
    "PRESETS_PATH",
    "YOUNG_RANGE_PA",
    "TissueConfig",
    "TissueHandle",
    "apply_physics_options",
    "graded_axis_m",
    "load_tissue_presets",
    "shell_mesh",
    "texcoord_of",
    "tissue_preset",
    "tissue_preset_names",
    "tissue_spec",
]

PRESETS_PATH = Path(__file__).with_name("presets") / "tissue.toml"
"""Named tissue physics presets (TissueConfig fields)."""

YOUNG_RANGE_PA: tuple[float, float] = (2.0e5, 4.0e5)
"""Young's modulus range [Pa] that keeps force-depth sound (0-5 N within ~6-12 mm)."""
FOUNDATION_SCALE_RANGE: tuple[float, float] = (0.75, 1.25)
"""Foundation-spring scale range (x nominal) for stiffness randomisation."""
HIDDEN_FLEX_GROUP = 3
"""Group of a flex whose faces a skin draws instead (MuJoCo's viewers draw groups 0-2)."""


@dataclass(frozen=True)
class TissueConfig:
    """The graded shell and the solver settings it was measured with (SI units).

    The defaults are preset ``default``; `tissue_preset` gives the others."""

    mesh: str = "rings"
    """Shell layout: "rings" (fine block + square rings) or "grid" (tensor grid)."""
    half_width_m: float = 0.030
    fine_half_width_m: float = 0.005
    texture_half_width_m: float = 0.0
    """Half width the texture spans [m] (0: the shell's); wider lets a visual surround (the
    robot scene's wall) continue the same texture seamlessly around the shell."""
    fine_cell_m: float = 0.0025
    coarse_cells: int = 3
    """Cells (grid) or rings (rings) per side outside the fine zone; 0: all fine (grid only)."""
    growth: float = 1.35
    young_pa: float = 2.85e5
    poisson: float = 0.45
    thickness_m: float = 0.003
    elastic_damping_s: float = 0.01
    foundation_n_per_m3: float = 0.95 * 5.0 / 0.002**2
    areal_density_kg_per_m2: float = 3.0
    radius_m: float = 0.001
    friction: float = 0.3
    solref: tuple[float, float] = (-1.0e6, -1.0e3)
    # dmin 0.5 (not the probe's 0.95): a softer first 0.5 mm removes contact chatter at onset.
    solimp: tuple[float, float, float] = (0.5, 0.99, 0.0005)
    timestep_s: float = 0.005
    tolerance: float = 1e-5
    ls_tolerance: float = 1e-6
    iterations: int = 100

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, valid: str) -> None:
            if not ok:
                raise InvalidSimOption(name, getattr(self, name), valid)

        if self.mesh not in MESH_LAYOUTS:
            raise InvalidSimOption("mesh", self.mesh, list(MESH_LAYOUTS))
        need(self.half_width_m > 0, "half_width_m", "> 0")
        need(
            0 < self.fine_half_width_m < self.half_width_m
            or (self.coarse_cells == 0 and self.fine_half_width_m == self.half_width_m),
            "fine_half_width_m",
            f"in (0, half_width_m={self.half_width_m}) (= it with coarse_cells 0)",
        )
        need(
            self.texture_half_width_m == 0.0 or self.texture_half_width_m >= self.half_width_m,
            "texture_half_width_m",
            f"0 (the shell's) or >= half_width_m={self.half_width_m}",
        )
        ratio = 2 * self.fine_half_width_m / self.fine_cell_m if self.fine_cell_m > 0 else 0.5
        need(
            self.fine_cell_m > 0 and abs(ratio - round(ratio)) < 1e-6,
            "fine_cell_m",
            "> 0 and dividing 2 * fine_half_width_m into whole cells",
        )
        need(
            isinstance(self.coarse_cells, int)
            and (1 if self.mesh == "rings" else 0) <= self.coarse_cells <= 10,
            "coarse_cells",
            "an int in [0, 10] ([1, 10] for rings)",
        )
        need(1.0 <= self.growth <= 3.0, "growth", "in [1, 3]")
        lo, hi = YOUNG_RANGE_PA
        need(lo <= self.young_pa <= hi, "young_pa", f"in [{lo:.3g}, {hi:.3g}] Pa")
        need(0.0 <= self.poisson < 0.5, "poisson", "in [0, 0.5)")
        need(0.0005 <= self.thickness_m <= 0.01, "thickness_m", "in [0.0005, 0.01] m")
        need(0 <= self.elastic_damping_s < math.inf, "elastic_damping_s", ">= 0, finite")
        need(0 < self.foundation_n_per_m3 < math.inf, "foundation_n_per_m3", "> 0, finite")
        need(0 < self.areal_density_kg_per_m2 < math.inf, "areal_density_kg_per_m2", "> 0, finite")
        need(0 < self.radius_m <= 0.005, "radius_m", "in (0, 0.005] m")
        need(0 <= self.friction < math.inf, "friction", ">= 0, finite")
        need(
            -math.inf < self.solref[0] < 0 and -math.inf < self.solref[1] < 0,
            "solref",
            "direct (negative) stiffness and damping, e.g. (-1e6, -1e3)",
        )
        dmin, dmax, width = self.solimp
        need(
            0 < dmin <= dmax < 1 and 0 < width < math.inf,
            "solimp",
            "(dmin, dmax, width): 0 < dmin <= dmax < 1, width > 0 [m]",
        )
        # dt = 10 ms was measured to tunnel or jump to 11 N; < 50 iterations loses contact.
        need(0 < self.timestep_s <= 0.005, "timestep_s", "in (0, 0.005] s")
        need(self.iterations >= 50, "iterations", ">= 50")
        need(0 < self.tolerance <= 1e-4, "tolerance", "in (0, 1e-4]")


def load_tissue_presets(path: Path) -> dict[str, dict[str, Any]]:
    """Presets from a TOML file: {name: {TissueConfig field: value}} (lists become tuples).

    Raises InvalidSimOption naming a key that is no TissueConfig field."""
    with Path(path).open("rb") as f:
        table = tomllib.load(f)
    names = {f.name for f in fields(TissueConfig)}
    for name, values in table.items():
        for key, value in values.items():
            if key not in names:
                raise InvalidSimOption(f"{Path(path).name} [{name}] field", key, sorted(names))
            if isinstance(value, list):
                values[key] = tuple(value)
    return table


@cache
def _presets() -> dict[str, dict[str, Any]]:
    return load_tissue_presets(PRESETS_PATH)


def tissue_preset_names() -> tuple[str, ...]:
    """Names `tissue_preset` accepts ("default" first)."""
    return tuple(_presets())


def tissue_preset(name: str = "default", **overrides: Any) -> TissueConfig:
    """The TissueConfig of preset `name` (robot/sim/presets/tissue.toml), with `overrides`."""
    table = _presets()
    if name not in table:
        raise InvalidSimOption("tissue preset", name, list(table))
    return replace(TissueConfig(**table[name]), **overrides)


def graded_axis_m(cfg: TissueConfig) -> np.ndarray:
    """Vertex coordinates along one axis through the centre [m]: uniform fine zone, geometric
    coarse cells (the grid's lines; the rings' half widths outside the fine block)."""
    return graded_axis(
        cfg.half_width_m, cfg.fine_half_width_m, cfg.fine_cell_m, cfg.coarse_cells, cfg.growth
    )


def shell_mesh(cfg: TissueConfig) -> ShellMesh:
    """The shell's vertices, triangles, pinned border and vertex areas in its plane."""
    x = graded_axis_m(cfg)
    if cfg.mesh == "grid":
        return grid_mesh(x)
    return rings_mesh(x, round(2 * cfg.fine_half_width_m / cfg.fine_cell_m))


def texcoord_of(cfg: TissueConfig, xy_m: np.ndarray) -> np.ndarray:
    """Texture coordinates of points in the shell's plane (local x, y [m]), (N, 2)."""
    extent = max(cfg.texture_half_width_m, cfg.half_width_m)
    return (np.asarray(xy_m, dtype=float) + extent) / (2 * extent)


_tributary_lengths_m = tributary_lengths  # the name the property tests import


def _fmt(values: np.ndarray | list[int]) -> str:
    items = np.ravel(values).tolist()
    return " ".join(f"{v:.9g}" if isinstance(v, float) else str(v) for v in items)


def _shell_mjcf(cfg: TissueConfig, name: str, material: str) -> str:
    mesh = shell_mesh(cfg)
    points = np.column_stack([mesh.points_m, np.zeros(len(mesh.points_m))])
    elements, border = mesh.elements, mesh.pinned
    texcoord = texcoord_of(cfg, mesh.points_m)
    mass_kg = cfg.areal_density_kg_per_m2 * (2 * cfg.half_width_m) ** 2
    return f"""<mujoco>
  <worldbody>
    <body name="{name}">
      <flexcomp name="{name}" type="direct" dim="2" dof="full" radius="{cfg.radius_m}"
                mass="{mass_kg:.9g}" material="{material}"
                point="{_fmt(points)}" element="{_fmt(elements)}" texcoord="{_fmt(texcoord)}">
        <contact condim="3" friction="{cfg.friction}" solref="{_fmt(np.array(cfg.solref))}"
                 solimp="{_fmt(np.array(cfg.solimp))}" selfcollide="none"/>
        <elasticity young="{cfg.young_pa}" poisson="{cfg.poisson}"
                    damping="{cfg.elastic_damping_s}" thickness="{cfg.thickness_m}"
                    elastic2d="both"/>
        <pin id="{_fmt(border)}"/>
      </flexcomp>
    </body>
  </worldbody>
</mujoco>"""


def tissue_spec(
    cfg: TissueConfig,
    *,
    texture_rgb: np.ndarray | None = None,
    name: str = "tissue",
    specular: float = 0.6,
    shininess: float = 0.85,
    pos_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
    look: TissueLook | None = None,
    surround_half_width_m: float = 0.0,
) -> mujoco.MjSpec:
    """A spec holding body `name` with the shell: the fine-zone centre at the body origin, the
    shell's outward normal its +z; the body sits at `pos_m` / `quat_wxyz` (in its parent).

    Attach it where the tissue goes (`parent.attach(spec, frame=...)`) or use it as the scene's
    root. `texture_rgb` (uint8 HxWx3) becomes material `name` (else a plain pink material).
    Physics options are not part of an attached spec: call `apply_physics_options` on the root.
    `look` (visual only; None keeps `specular`/`shininess` and the flex's own faces): with a
    "skin" surface the shell (and, if `surround_half_width_m` > 0, the wall out to it) renders
    as one watertight skin and the flex's faces are hidden (group 3, robot.sim.tissue_skin).
    """
    spec = mujoco.MjSpec.from_string(_shell_mjcf(cfg, name, name))
    q = np.asarray(quat_wxyz, dtype=float)
    if q.shape != (4,) or not np.isfinite(q).all() or abs(np.linalg.norm(q) - 1.0) > 1e-6:
        raise InvalidSimOption("quat_wxyz", quat_wxyz, "a unit quaternion (w, x, y, z)")
    body = spec.body(name)
    body.pos, body.quat = list(map(float, pos_m)), list(q)
    if look is not None:
        specular, shininess = look.tissue_specular, look.tissue_shininess
    mat = spec.add_material(name=name, specular=specular, shininess=shininess, reflectance=0.0)
    if texture_rgb is None:
        mat.rgba = [0.85, 0.5, 0.5, 1.0]
    else:
        img = np.ascontiguousarray(texture_rgb, dtype=np.uint8)
        if img.ndim != 3 or img.shape[2] != 3:
            raise InvalidSimOption("texture_rgb.shape", img.shape, "(H, W, 3) uint8")
        if look is not None and look.colour_in_material:
            img, colour = split_texture_colour(img)
            mat.rgba = [*colour, 1.0]
        tex = spec.add_texture(
            name=name,
            type=mujoco.mjtTexture.mjTEXTURE_2D,
            width=img.shape[1],
            height=img.shape[0],
            nchannel=3,
        )
        tex.data = img.tobytes()
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
    if look is not None and look.surface == "skin":
        from robot.sim.tissue_skin import add_tissue_skin  # it builds on this module

        add_tissue_skin(
            spec,
            cfg,
            look,
            name=name,
            material=name,
            surround_half_width_m=surround_half_width_m,
        )
        spec.flex(name).group = HIDDEN_FLEX_GROUP
    return spec


def apply_physics_options(spec: mujoco.MjSpec, cfg: TissueConfig) -> None:
    """The solver settings the shell needs: discrete integrator, CG, refsafe off, dt 5 ms."""
    opt = spec.option
    opt.timestep = cfg.timestep_s
    opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    opt.solver = mujoco.mjtSolver.mjSOL_CG
    opt.tolerance = cfg.tolerance
    opt.ls_tolerance = cfg.ls_tolerance
    opt.iterations = cfg.iterations
    opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_REFSAFE)
    spec.memory = max(spec.memory, 200 * 2**20)


class TissueHandle:
    """The compiled shell in a model: foundation springs, stiffness rescaling, deflection.

    Binding sets the foundation springs (they depend on each vertex's covered area, which the
    compiler does not know). Nothing here recompiles.
    """

    def __init__(self, model: mujoco.MjModel, cfg: TissueConfig, name: str = "tissue") -> None:
        flex_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, name)
        if flex_id < 0:
            names = [
                mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_FLEX, i) for i in range(model.nflex)
            ]
            raise InvalidSimOption("tissue name", name, names or ["(no flex in model)"])
        self.model, self.cfg, self.name, self.flex_id = model, cfg, name, flex_id
        self.mesh = mesh = shell_mesh(cfg)
        adr, num = model.flex_vertadr[flex_id], model.flex_vertnum[flex_id]
        if num != len(mesh.points_m):
            raise InvalidSimOption(
                "cfg",
                f"a {cfg.mesh} mesh of {len(mesh.points_m)} vertices",
                f"the config flex {name!r} was built with ({num} vertices)",
            )
        self.vert_body = np.array(model.flex_vertbodyid[adr : adr + num])
        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        self.body_id = body_id
        joints, stiff = [], []
        for v, b in enumerate(self.vert_body):
            if b == body_id or model.body_jntnum[b] == 0:
                continue  # pinned border vertex
            k = cfg.foundation_n_per_m3 * mesh.area_m2[v]
            ja = model.body_jntadr[b]
            for q in range(ja, ja + model.body_jntnum[b]):
                joints.append(q)
                stiff.append(k)
        self.joint_ids = np.array(joints, dtype=np.int64)
        self.nominal_stiffness_n_per_m = np.array(stiff)
        # Both elastic blocks are linear in Young's modulus at fixed poisson (checked in tests).
        self.nominal_flex_stiffness = np.array(self._slice("flex_stiffness"))
        self.nominal_flex_bending = np.array(self._slice("flex_bending"))
        self.centre_vertex = mesh.centre
        self.young_pa, self.foundation_scale = cfg.young_pa, 1.0
        self.set_stiffness(cfg.young_pa, 1.0)

    def _slice(self, field: str) -> np.ndarray:
        """This flex's block of a per-flex array (`flex_stiffness`, `flex_bending`), a view."""
        m = self.model
        arr = getattr(m, field)
        adr = getattr(m, field + "adr")
        start = int(adr[self.flex_id])
        end = int(adr[self.flex_id + 1]) if self.flex_id + 1 < m.nflex else arr.shape[0]
        return arr[start:end]

    def set_stiffness(self, young_pa: float, foundation_scale: float = 1.0) -> None:
        """Rescale the shell's Young's modulus [Pa] and the foundation springs (x nominal)."""
        lo, hi = YOUNG_RANGE_PA
        if not lo <= young_pa <= hi:
            raise InvalidSimOption("young_pa", young_pa, f"in [{lo:.3g}, {hi:.3g}] Pa")
        flo, fhi = FOUNDATION_SCALE_RANGE
        if not flo <= foundation_scale <= fhi:
            raise InvalidSimOption("foundation_scale", foundation_scale, f"in [{flo}, {fhi}]")
        self.model.jnt_stiffness[self.joint_ids] = foundation_scale * self.nominal_stiffness_n_per_m
        scale = young_pa / self.cfg.young_pa
        self._slice("flex_stiffness")[:] = self.nominal_flex_stiffness * scale
        self._slice("flex_bending")[:] = self.nominal_flex_bending * scale
        self.young_pa, self.foundation_scale = float(young_pa), float(foundation_scale)

    def vertices_w(self, data: mujoco.MjData) -> np.ndarray:
        """World positions of the shell's vertices [m], (n*n, 3)."""
        adr = self.model.flex_vertadr[self.flex_id]
        return np.array(data.flexvert_xpos[adr : adr + len(self.vert_body)])

    def rest_vertices_w(self, data: mujoco.MjData) -> np.ndarray:
        """Undeformed vertex positions in world [m] (from the shell body's pose)."""
        p = self.mesh.points_m
        local = np.column_stack([p, np.zeros(len(p))])
        R = data.xmat[self.body_id].reshape(3, 3)
        return data.xpos[self.body_id] + local @ R.T

    def normal_w(self, data: mujoco.MjData) -> np.ndarray:
        """The undeformed shell's outward normal in world (the body's +z)."""
        return np.array(data.xmat[self.body_id].reshape(3, 3)[:, 2])
