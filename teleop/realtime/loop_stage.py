"""The lockstep loop's stages driven by the real-time workers.

`LoopSimStage` runs a `teleop.loop.LockstepLoop`'s stages on the physics thread: at each
control tick (every 1 / control_rate_hz of simulated time) `read_masters`, `map` and
`solve` (clamp + RCM IK), then the joint targets go to the simulation; it steps the
simulation one 5 ms step at a time (the loop's own `physics` stage steps a whole tick, and
the real-time pacing needs to stop between steps) and reports every frame as its state falls
due. At the end of a tick it writes the loop's trace row (`observe`: the masters' cues and
the trace), with the estimate and the haptic command that are in effect in the real-time
workers at that moment. The loop's own `haptics` stage is not used: the haptic I/O worker
renders on the loop's virtual Omega 7s on the wall clock instead.

`fill` snapshots the state for capture and returns the loop's `FrameContext` at it (the
tips, the camera pose and the true forces): the estimator stage reads it from the frame.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from teleop.clamp import ClampResult
from teleop.loop import LockstepLoop
from teleop.mapping import MappingStep
from teleop.realtime.frame import CapturedFrame, CommandSet
from teleop.realtime.mj_renderer import MjSnapshotRenderer
from teleop.trace import EstimateRecord

__all__ = ["LoopSimStage"]


class LoopSimStage:
    """The SimStage of a LockstepLoop (see the module docstring).

    trace: keep the loop's trace rows and estimate records (a bounded run); False for
    benchmarks and soaks, which must not grow with the run's length (the rows are still
    built: observe() also gives the masters their cues).
    """

    def __init__(self, loop: LockstepLoop, renderer: MjSnapshotRenderer, *, trace: bool = True):
        self.loop = loop
        self.renderer = renderer
        self.trace = trace
        self.steps_per_tick = loop.steps_per_tick
        self.ticks = 0
        self._steps = 0
        self._res: ClampResult | None = None
        self._step: MappingStep | None = None
        self._mailbox_read: Callable[[], CommandSet | None] = lambda: None
        self._current: Mapping[str, Any] = {}
        self._sim_now: Callable[[], float] = lambda: float("nan")

    def attach(
        self,
        latest: Callable[[], CommandSet | None],
        current: Mapping[str, Any],
        sim_now: Callable[[], float],
    ) -> None:
        """Where the trace rows read what the workers have in effect: the latest command set,
        the haptic I/O worker's rendered commands, and the simulated time reached now."""
        self._mailbox_read, self._current, self._sim_now = latest, current, sim_now

    # SimStage ---------------------------------------------------------------------------
    @property
    def dt_s(self) -> float:
        return self.loop.sim.dt_s

    @property
    def time_s(self) -> float:
        return self.loop.sim.time_s

    def steps_until_event(self) -> int:
        return self.steps_per_tick - self._steps % self.steps_per_tick

    def advance(self, n: int, on_frame: Callable[[int], None]) -> None:
        loop = self.loop
        for _ in range(n):
            if self._steps % self.steps_per_tick == 0:
                self._control()
            loop.sim.step(1)
            self._steps += 1
            k = loop.sim.frame_index()
            if k is not None:
                on_frame(k)
            if self._steps % self.steps_per_tick == 0:
                self._end_tick()

    def fill(self, buffer: Any) -> Mapping[str, Any]:
        self.renderer.fill(buffer, self.loop.sim.data)
        context = self.loop.frame_context(self.loop.sim.reading())
        return {"context": context, "force_n": dict(context.force_true_n)}

    # the loop's stages ------------------------------------------------------------------
    def _control(self) -> None:
        loop = self.loop
        states = loop.read_masters(self.ticks * loop.dt_ctrl_s)
        step = loop.map(states)
        res = loop.solve(step.targets)
        # what observe() writes as the tick's events (as LockstepLoop.tick assembles them)
        pending = getattr(loop, "_pending_events", [])
        loop._tick_events = [*pending, *step.events, *res.events]
        loop._pending_events = []
        loop.sim.set_solution(res.solution)
        self._step, self._res = step, res

    def _end_tick(self) -> None:
        loop = self.loop
        self.ticks += 1
        if self._res is None or self._step is None:
            return
        latest = self._mailbox_read()
        for side, ch in loop.channels.items():
            if latest is not None and latest.estimates and side in latest.estimates:
                ch.estimate = latest.estimates[side]
            command = self._current.get(side)
            if command is not None:
                ch.command = command
        reading = loop.sim.reading()
        loop.observe(reading.t_s, self._res, self._step, reading)  # cues to the masters, a row
        if not self.trace:
            loop.rows.clear()  # a benchmark keeps no trace: memory must not grow with time
        loop._last = self._res

    def record(self, frame: CapturedFrame, published: CommandSet) -> None:
        """An estimate record per side (the loop's estimates.csv), in simulated time: the
        frame's state time and the simulated time the physics had reached when the command
        was issued (called on the inference thread right after the issue)."""
        if not self.trace or not published.estimates:
            return
        t_effect = self._sim_now()
        truth = frame.truth.get("force_n", {})
        for side, e in published.estimates.items():
            self.loop.estimates.append(
                EstimateRecord(
                    side,
                    frame.t_sim_s,
                    t_effect,
                    float(e.force_n),
                    float(e.sigma_n),
                    bool(getattr(e, "withheld", False)),
                    bool(getattr(e, "in_view", True)),
                    float(truth.get(side, float("nan"))),
                )
            )
