"""Property tests: frame pacing and the graded shell's geometry hold for every valid input."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from robot.sim.render import FramePacer
from robot.sim.tissue import TissueConfig, _tributary_lengths_m, graded_axis_m


@settings(max_examples=60, deadline=None)
@given(
    dt_ms=st.sampled_from([1.0, 2.0, 2.5, 4.0, 5.0]),
    rate=st.floats(10.0, 200.0),
    n_steps=st.integers(1, 3000),
)
def test_pacer_frames_are_due_and_on_time(dt_ms: float, rate: float, n_steps: int) -> None:
    dt = dt_ms / 1000
    assume(rate <= 1 / dt)
    p = FramePacer(dt, rate)
    steps = p.frames_until(n_steps)
    k = np.arange(len(steps))
    t = np.array(steps) * dt
    assert steps[0] == 0 and np.all(np.diff(steps) >= 1)
    assert np.all(t >= k / rate - 1e-9) and np.all(t < k / rate + dt + 1e-9)
    assert len(steps) == int(np.floor((n_steps - 1) * dt * rate + 1e-9)) + 1
    assert all(p.frame_at_step(s) == i for i, s in enumerate(steps))
    assert sum(p.frame_at_step(s) is not None for s in range(n_steps)) == len(steps)


@settings(max_examples=60, deadline=None)
@given(
    half=st.floats(0.02, 0.05),
    fine_cells=st.integers(2, 10),
    cell=st.floats(0.001, 0.003),
    coarse=st.integers(1, 5),
    growth=st.floats(1.0, 2.5),
)
def test_graded_axis_is_symmetric_monotone_and_covers_the_patch(
    half: float, fine_cells: int, cell: float, coarse: int, growth: float
) -> None:
    fine_half = fine_cells * cell / 2
    assume(fine_half < half)
    cfg = TissueConfig(
        half_width_m=half,
        fine_half_width_m=fine_half,
        fine_cell_m=cell,
        coarse_cells=coarse,
        growth=growth,
    )
    x = graded_axis_m(cfg)
    assert len(x) == fine_cells + 1 + 2 * coarse
    assert np.all(np.diff(x) > 0)
    np.testing.assert_allclose(x, -x[::-1], atol=1e-12)
    assert x[0] == -half and x[-1] == half
    # Tributary lengths tile the patch exactly: the foundation springs cover its whole area.
    assert np.isclose(_tributary_lengths_m(x).sum(), 2 * half, rtol=1e-12)
