"""`silsim dataset --scene robot`: sequences recorded from the loop in the robot scene.

The generator owns what makes a data set: the per-sequence plans (perception.data.robot_plan),
the folder (resumable: complete sequences are kept, an interrupted one is redone), the
metadata (scene, regime, protocol, seed, each sequence's stiffness and camera pose) and the
progress bar. Running a sequence (building the loop with the plan's start pose, scripted
masters that follow `ProtocolController`, the randomisation, and attaching the recorder) is
the caller's `run_sequence(plan, protocol, regime, make_recorder) -> dict`: the loop lives in
teleop, which perception may not import. `make_recorder(sim)` returns the
`RobotFrameRecorder` to attach as an observer; the dict returned is stored as that
sequence's metadata (stiffness, ...).

Deterministic: sequence k depends only on (seed, k) and the run is lockstep.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

from tqdm import tqdm

from perception.data.dataset import DatasetWriter, load_dataset
from perception.data.generation import REGIMES, GenerationResult
from perception.data.robot_plan import (
    ROBOT_PROTOCOLS,
    TOOL_CHOICES,
    RobotProtocol,
    RobotSequencePlan,
    robot_sequence_plan,
)
from perception.data.robot_recorder import RobotFrameRecorder
from perception.errors import DatasetWriteError, UnknownChoice, check_seed

__all__ = ["RunSequence", "generate_robot_dataset"]

RunSequence = Callable[
    [RobotSequencePlan, RobotProtocol, str, Callable[[Any], RobotFrameRecorder]], dict
]


def generate_robot_dataset(
    out_dir: str | os.PathLike,
    run_sequence: RunSequence,
    sequences: int = 40,
    seed: int = 0,
    protocol: RobotProtocol | str = "paper",
    regime: str = "specimen",
    tools: str = "either",
    progress: bool = True,
) -> GenerationResult:
    """Record `sequences` robot-scene sequences into out_dir (resumable)."""
    root = os.fspath(out_dir)
    if regime not in REGIMES:
        raise UnknownChoice("regime", regime, REGIMES)
    if tools not in TOOL_CHOICES:
        raise UnknownChoice("tools", tools, TOOL_CHOICES)
    if isinstance(protocol, str):
        if protocol not in ROBOT_PROTOCOLS:
            raise UnknownChoice("protocol", protocol, sorted(ROBOT_PROTOCOLS))
        protocol = ROBOT_PROTOCOLS[protocol]
    if sequences < 1:
        raise DatasetWriteError(root, f"sequences={sequences} must be >= 1")
    check_seed(seed)
    every = 1  # every frame the loop renders for its estimator: 6 Hz
    with DatasetWriter(root, image_size_px=protocol.size_px) as writer:
        meta = writer.manifest.get("meta")
        wanted = {
            "seed": seed,
            "protocol": json.loads(json.dumps(asdict(protocol))),  # as stored (lists)
            "regime": regime,
            "tools": tools,
            "scene": "robot",
            # data sets before it pressed the left tool 8 mm from the shell's pinned border
            "tissue_fine_zone": "under the pressing instrument",
        }
        if meta and any(meta.get(k) != v for k, v in wanted.items()):
            raise DatasetWriteError(
                root,
                "folder holds a dataset of another seed/protocol/regime/tools/scene/tissue "
                f"({ {k: meta.get(k) for k in wanted} }); use a new --out or the same options",
            )
        writer.set_meta(
            **wanted,
            sequences=sequences,
            generator="perception.data.robot_generation",
            labels="per instrument: true tip-tissue contact force at frame mid-exposure [N]",
        )
        info = dict(writer.manifest["meta"].get("sequence_info", {}))
        todo = [k for k in range(sequences) if not writer.is_complete(f"rob{k:04d}")]
        frames = 0
        bar = tqdm(todo, desc="sequences", unit="seq", file=sys.stderr, disable=not progress)
        for k in bar:
            plan = robot_sequence_plan(seed, k, protocol, tools)
            made: list[RobotFrameRecorder] = []

            def make(sim, plan=plan, made=made) -> RobotFrameRecorder:
                made.append(RobotFrameRecorder(sim, writer, plan, every))
                return made[-1]

            extra = run_sequence(plan, protocol, regime, make)
            frames += sum(r.frames for r in made)
            info[plan.sequence_id] = {**plan._asdict(), **(extra or {})}
            writer.set_meta(sequence_info=info)
            writer.mark_complete(plan.sequence_id)
            bar.set_postfix(images=frames)  # labels.csv: a row per instrument and image
    total = len(load_dataset(root, check_files=False))  # rows: one per instrument and frame
    return GenerationResult(root, sequences, len(todo), total)
