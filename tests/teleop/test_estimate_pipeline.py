"""The loop's estimator thread: results in order, when due, identical to inline calls; its
errors reach the loop; the loop's calls run off the main thread."""

import dataclasses
import threading
import time

import numpy as np
import pytest

from teleop.estimate_pipeline import EstimatePipeline
from teleop.estimators.base import Estimator, FrameContext
from teleop.estimators.oracle import OracleConfig, OracleEstimator
from teleop.loop import LockstepLoop
from teleop.scenarios import load_scenario


def _ctx(t_s: float, force_n: float = 1.0) -> FrameContext:
    tips = {"left": np.zeros(3), "right": np.zeros(3)}
    return FrameContext(t_s, tips, np.eye(4), 60.0, {"left": force_n, "right": 0.0})


class Recording(Estimator):
    """Delegates to a seeded noisy oracle; records where and on what it was called."""

    needs_frame = False

    def __init__(self, busy_s: float = 0.0, fail_at_s: float | None = None) -> None:
        self.inner = OracleEstimator(OracleConfig(noise_std_n=0.1), seed=4)
        self.busy_s, self.fail_at_s = busy_s, fail_at_s
        self.threads: list[str] = []
        self.times: list[float] = []

    def estimate(self, frame, context):
        self.threads.append(threading.current_thread().name)
        self.times.append(context.t_exposure_s)
        if self.fail_at_s is not None and context.t_exposure_s >= self.fail_at_s:
            raise RuntimeError("injected estimator failure")
        t_end = time.thread_time() + self.busy_s
        while time.thread_time() < t_end:  # CPU work, as a network's
            pass
        return self.inner.estimate(frame, context)


def test_results_come_when_due_in_order_and_equal_inline_calls():
    pipe = EstimatePipeline(Recording(busy_s=0.003))
    contexts = [_ctx(0.1 * k, force_n=0.5 * k) for k in range(5)]
    for c in contexts:
        pipe.submit(c.t_exposure_s + 0.04, None, c)
    assert list(pipe.due(0.0)) == []  # nothing is due before its effect time
    first = list(pipe.due(0.15))  # effects 0.04 and 0.14
    rest = list(pipe.due(10.0))
    pipe.close()

    def forces(out):
        return {side: e.force_n for side, e in out.items()}

    got = [(e, c.t_exposure_s, forces(out)) for e, c, out in first + rest]
    inline = Recording()
    want = [
        (c.t_exposure_s + 0.04, c.t_exposure_s, forces(inline.estimate(None, c))) for c in contexts
    ]
    assert len(first) == 2 and got == want
    assert pipe.cpu_s >= 5 * 0.003  # the estimator thread's own CPU time is accounted


def test_an_estimator_error_reaches_the_loop_when_its_result_is_taken():
    pipe = EstimatePipeline(Recording(fail_at_s=0.2))
    for k in range(4):
        pipe.submit(0.1 * k, None, _ctx(0.1 * k))
    assert len(list(pipe.due(0.1))) == 2
    with pytest.raises(RuntimeError, match="injected estimator failure"):
        list(pipe.due(1.0))
    pipe.close()


@pytest.mark.parametrize("latency_s", [0.0, 0.04])
def test_the_loop_estimates_off_the_main_thread_and_records_each_at_its_effect(latency_s):
    sc = load_scenario("indentation")
    sc = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, latency_s=latency_s))
    est = Recording(busy_s=0.002)
    res = LockstepLoop(sc, est, seconds=1.0).run()
    assert est.threads and set(est.threads) == {"silsim-estimator_0"}
    assert est.times == sorted(est.times) and len(est.times) == 6  # 6 Hz for 1 s
    assert len(res.estimates) == 2 * len(est.times)
    for r in res.estimates:
        assert r.t_effect_s == pytest.approx(r.t_exposure_s + latency_s)
    assert res.estimator_cpu_s >= 6 * 0.002


def test_an_estimator_error_ends_the_loop_run_and_stops_its_thread():
    est = Recording(fail_at_s=0.3)
    loop = LockstepLoop(load_scenario("indentation"), est, seconds=1.0)
    with pytest.raises(RuntimeError, match="injected estimator failure"):
        loop.run()
    assert not any(t.name.startswith("silsim-estimator") for t in threading.enumerate())
