"""Render a labelled force dataset from the bench indentation scene (the paper's protocol).

Each sequence ("video") is one specimen seen from one view (frontal, lateral, oblique) under
its own randomisation (camera jitter, light 40-150 %, tissue colour/specularity; stiffness
too in the `cross-specimen` regime).
The tip hovers, then presses and holds one force level in each 1 N bin of 0-5 N (visited in
a random order, closed loop on depth), drags tangentially while pressed (traction) at one of
them, and unloads. Frames are kept at `record_rate_hz` of the 60 FPS stream; each is
labelled with the true tip-tissue contact force at its mid-exposure time, the tip's projected
pixel position and visibility, and the indentation depth along the tool axis.

Tissue regimes (`REGIMES`): `specimen` (default) is one tissue preparation, as the study's
bench: stiffness at the documented nominal values (`TissueConfig.young_pa`, foundation x1) in
every sequence, everything else varies. `cross-specimen` draws stiffness per sequence over
the documented range (`robot.sim.randomize`: Young 2.0e5-4.0e5 Pa, foundation x0.75-1.25):
stiffness is not visible in a frame, which sets a floor under any image-only estimator
(`perception.evaluation.oracle_floor`). The regime and each sequence's stiffness are in the
manifest's metadata.

Deterministic: sequence k depends only on (seed, k), so an interrupted run resumes by
regenerating exactly the sequences that were not complete.
"""

from __future__ import annotations

import os
import sys
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from haptics.bands import FORCE_RANGE_MAX_N
from perception.data.dataset import DatasetWriter, load_dataset
from perception.data.projection import capsule_end_w, tip_pixel
from perception.errors import DatasetWriteError, UnknownChoice, check_seed

__all__ = [
    "PROTOCOLS",
    "REGIMES",
    "SIZE_RANGE_PX",
    "GenerationResult",
    "Protocol",
    "generate_dataset",
    "sequence_plan",
]

SIZE_RANGE_PX = (16, 1024)
"""Image sizes [px] a bench protocol takes."""

REGIMES = ("specimen", "cross-specimen")
"""Tissue regimes: one preparation (nominal stiffness) or stiffness drawn per sequence."""

SPECIMENS = 6
"""Distinct tissue textures ("specimens"); sequence k uses specimen k mod SPECIMENS."""


@dataclass(frozen=True)
class Protocol:
    """Timing of one sequence [s, N, Hz, m]."""

    hover_s: float = 1.5
    hover_height_m: float = 0.004
    hold_s: float = 2.5
    # Worst approach: hover height + ~9.5 mm depth at 5 N, at the scene's 2 mm/s speed limit.
    settle_timeout_s: float = 10.0
    traction_s: float = 4.0
    traction_m: float = 0.003
    unload_s: float = 3.0
    force_max_n: float = 4.95
    levels: int = 5
    record_rate_hz: float = 7.5
    size_px: int = 128

    def __post_init__(self) -> None:
        checks = {
            "hover_s": self.hover_s >= 0,
            "hover_height_m": 0 <= self.hover_height_m <= 0.01,
            "hold_s": self.hold_s > 0,
            "settle_timeout_s": self.settle_timeout_s > 0,
            "traction_s": self.traction_s >= 0,
            "traction_m": 0 <= self.traction_m <= 0.005,
            "unload_s": self.unload_s > 0,
            "force_max_n": 0 < self.force_max_n <= FORCE_RANGE_MAX_N,
            "levels": 1 <= self.levels <= 10,
            "record_rate_hz": 0 < self.record_rate_hz <= 60.0,
            "size_px": SIZE_RANGE_PX[0] <= self.size_px <= SIZE_RANGE_PX[1],
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise DatasetWriteError("<protocol>", f"invalid protocol field(s) {bad}: {self}")


PROTOCOLS: dict[str, Protocol] = {
    # ~35 s of simulated time and ~265 frames a sequence: 40 sequences give ~10,000 frames.
    "paper": Protocol(),
    # Seconds a sequence, for tests and smoke runs.
    "tiny": Protocol(
        hover_s=0.2,
        hover_height_m=0.001,
        hold_s=0.3,
        settle_timeout_s=5.0,
        traction_s=0.4,
        traction_m=0.001,
        unload_s=0.6,
        force_max_n=2.5,
        levels=2,
        record_rate_hz=10.0,
        size_px=48,
    ),
}


class SequencePlan(NamedTuple):
    """What sequence k of a run does (all drawn from (seed, k))."""

    sequence_id: str
    view: str
    specimen: int
    levels_n: tuple[float, ...]
    traction_level: int
    randomization_seed: int


class GenerationResult(NamedTuple):
    root: str
    sequences: int
    sequences_generated: int
    frames: int


def sequence_plan(seed: int, k: int, protocol: Protocol, views: tuple[str, ...]) -> SequencePlan:
    """The plan of sequence k: view cycles so every split holds every view."""
    rng = np.random.default_rng([seed, k])
    width = protocol.force_max_n / protocol.levels
    levels = [float(rng.uniform(i * width, (i + 1) * width)) for i in range(protocol.levels)]
    order = rng.permutation(protocol.levels)
    return SequencePlan(
        sequence_id=f"seq{k:04d}",
        view=views[k % len(views)],
        specimen=k % SPECIMENS,
        levels_n=tuple(levels[i] for i in order),
        traction_level=int(rng.integers(protocol.levels)),
        randomization_seed=int(rng.integers(2**31)),
    )


class _Recorder:
    """Keeps every n-th 60 FPS frame of the scene and writes it with its true force."""

    def __init__(self, scene, writer: DatasetWriter, plan: SequencePlan, every: int) -> None:
        self.scene, self.writer, self.plan, self.every = scene, writer, plan, every
        self.frames = 0
        self._seen = 0
        m = scene.model
        self._cam = m.camera(plan.view).id
        self._tip_geom = m.geom("tip").id
        self._tip_radius_m = float(m.geom_size[self._tip_geom, 0])

    def run(self, seconds: float) -> None:
        for _ in range(max(1, round(seconds / self.scene.model.opt.timestep))):
            self.step()

    def step(self):
        sample = self.scene.step()[0]
        if self.scene.frame_due():
            if self._seen % self.every == 0:
                frame = self.scene.render(self.plan.view)  # updates the camera pose too
                m, d = self.scene.model, self.scene.data
                tip = tip_pixel(
                    m,
                    d,
                    self._cam,
                    capsule_end_w(d, self._tip_geom, m),
                    frame.image.shape[1],
                    self._tip_radius_m,
                    (self._tip_geom,),
                )
                self.writer.add(
                    frame.image,
                    max(sample.force_n, 0.0),
                    self.plan.sequence_id,
                    self.plan.view,
                    frame.t_exposure_s,
                    tool="tip",
                    tip_px=(tip.u_px, tip.v_px),
                    tip_visible=tip.visible,
                    tip_px_per_m=tip.px_per_m,
                    depth_m=sample.depth_m,
                )
                self.frames += 1
            self._seen += 1
        return sample

    def settle(self, target_n: float, timeout_s: float, tol_n: float = 0.03) -> None:
        """Step (recording) until the held force is within tol_n for 0.1 s, or timeout."""
        dt = self.scene.model.opt.timestep
        still = 0
        for _ in range(round(timeout_s / dt)):
            still = still + 1 if abs(self.step().force_n - target_n) < tol_n else 0
            if still * dt >= 0.1:
                return


def _render_sequence(
    writer: DatasetWriter, plan: SequencePlan, protocol: Protocol, regime: str
) -> tuple[int, dict[str, float]]:
    from robot.sim.bench_scene import BenchConfig, BenchScene

    config = BenchConfig(texture_seed=plan.specimen, size_px=protocol.size_px)
    with BenchScene(config) as scene:
        # Before contact (stiffness changes physics). The stiffness draw is made either way,
        # so both regimes see the same lights, colours and camera jitter for a seed.
        scene.randomizer().apply(plan.randomization_seed, stiffness=regime == "cross-specimen")
        stiffness = {
            "young_pa": float(scene.tissue.young_pa),
            "foundation_scale": float(scene.tissue.foundation_scale),
        }
        every = max(1, round(config.frame_rate_hz / protocol.record_rate_hz))
        rec = _Recorder(scene, writer, plan, every)
        scene.set_target(depth_m=-protocol.hover_height_m)  # hover above the surface
        rec.run(protocol.hover_s)
        for i, level in enumerate(plan.levels_n):
            scene.hold_force(level)
            rec.settle(level, protocol.settle_timeout_s)
            rec.run(protocol.hold_s)
            if i == plan.traction_level and protocol.traction_s > 0:
                quarter = protocol.traction_s / 4
                for goal in (protocol.traction_m, -protocol.traction_m, 0.0):
                    scene.set_target(traction_m=goal)
                    rec.run(quarter if goal == 0.0 else 1.5 * quarter)
        scene.hold_force(None)
        scene.set_target(depth_m=-protocol.hover_height_m)
        rec.run(protocol.unload_s)
    return rec.frames, stiffness


def generate_dataset(
    out_dir: str | os.PathLike,
    sequences: int = 40,
    seed: int = 0,
    protocol: Protocol | str = "paper",
    size_px: int | None = None,
    progress: bool = True,
    regime: str = "specimen",
) -> GenerationResult:
    """Render `sequences` sequences into out_dir (resumable); returns what is on disk."""
    from robot.sim.bench_scene import VIEWS

    if regime not in REGIMES:
        raise UnknownChoice("regime", regime, REGIMES)
    if isinstance(protocol, str):
        if protocol not in PROTOCOLS:
            raise DatasetWriteError(
                os.fspath(out_dir),
                f"unknown protocol {protocol!r}; choose one of {sorted(PROTOCOLS)}",
            )
        protocol = PROTOCOLS[protocol]
    if size_px is not None:
        protocol = Protocol(**{**asdict(protocol), "size_px": size_px})
    if sequences < 1:
        raise DatasetWriteError(os.fspath(out_dir), f"sequences={sequences} must be >= 1")
    check_seed(seed)
    views = tuple(VIEWS)
    with DatasetWriter(out_dir, image_size_px=protocol.size_px) as writer:
        meta = writer.manifest.get("meta")
        wanted = {"seed": seed, "protocol": asdict(protocol), "regime": regime}
        if meta and any(meta.get(k) != v for k, v in wanted.items()):
            raise DatasetWriteError(
                os.fspath(out_dir),
                "folder holds a dataset of another "
                f"seed/protocol/regime ({ {k: meta.get(k) for k in wanted} }); "
                "use a new --out or the same options",
            )
        writer.set_meta(
            **wanted,
            sequences=sequences,
            views=list(views),
            specimens=SPECIMENS,
            scene="bench",
            generator="perception.data.generation",
            labels="true tip-tissue contact force magnitude at frame mid-exposure [N]",
        )
        stiffness_of = dict(writer.manifest["meta"].get("sequence_stiffness", {}))
        todo = [k for k in range(sequences) if not writer.is_complete(f"seq{k:04d}")]
        frames = 0
        bar = tqdm(todo, desc="sequences", unit="seq", file=sys.stderr, disable=not progress)
        for k in bar:
            plan = sequence_plan(seed, k, protocol, views)
            n, stiffness = _render_sequence(writer, plan, protocol, regime)
            frames += n
            stiffness_of[plan.sequence_id] = stiffness
            writer.set_meta(sequence_stiffness=stiffness_of)
            writer.mark_complete(plan.sequence_id)
            bar.set_postfix(frames=frames)
    total = len(load_dataset(out_dir, check_files=False))
    return GenerationResult(os.fspath(out_dir), sequences, len(todo), total)
