"""The bench checkpoint that ships (perception/models/bench) works on the bench scene's frames,
and its card is what its measured files give."""

import numpy as np
import pytest

from perception.model.checkpoint import load_checkpoint
from perception.runtime.shipped import BENCH_CHECKPOINT, BENCH_MODEL_DIR, shipped_estimator

BENCH_CARD = BENCH_MODEL_DIR / "MODEL_CARD.md"


def test_bench_checkpoint_and_card_are_in_the_repository():
    ck = load_checkpoint(BENCH_CHECKPOINT)
    assert ck.input_size_px == 128 and ck.sigma_p95_n > 0
    assert ck.training["split"]["kind"] == "sequence"
    card = BENCH_CARD.read_text()
    assert BENCH_CHECKPOINT.name in card and "Held-out test sequences" in card


@pytest.fixture(scope="module")
def bench_frames():
    """An oblique bench frame with the tip hovering (0 N) and one pressed to 4 N."""
    from robot.sim.bench_scene import BenchConfig, BenchScene
    from robot.sim.look import load_look

    # The shipped model was trained on frames of the "reference" look (the renderer before
    # the watertight skin and the endoscope light, robot.sim.look): test it on those.
    with BenchScene(BenchConfig(size_px=128, look=load_look("reference"))) as scene:
        scene.set_target(depth_m=-0.003)
        scene.run_until_settled()
        idle = scene.render("oblique").image
        scene.hold_force(4.0)
        samples = scene.run_until_settled(max_s=12.0)
        pressed = scene.render("oblique").image
    return idle, pressed, samples[-1].force_n


def test_bench_estimator_orders_idle_and_pressed_frames(bench_frames):
    idle, pressed, force_n = bench_frames
    assert abs(force_n - 4.0) < 0.05
    est = shipped_estimator(BENCH_CHECKPOINT, backend="torch")
    low, high = est.estimate(idle, 0.0), est.estimate(pressed, 1.0)
    for e in (low, high):
        assert np.isfinite(e.force_n) and 0.0 <= e.force_n <= 5.0 and e.sigma_n >= 0.0
    assert low.raw_force_n < 1.0 < 2.5 < high.raw_force_n
    assert high.t_exposure_s == 1.0


def test_model_card_is_exactly_what_the_measured_files_give():
    import json

    from perception.evaluation.model_card import model_card

    def read(name):
        return json.loads((BENCH_MODEL_DIR / "eval" / name).read_text())

    text = model_card(
        str(BENCH_CHECKPOINT),
        read("metrics.json"),
        read("transfer_final_code_metrics.json"),
        read("bench_perception.json"),
        read("stiffness_floor.json"),
        (BENCH_MODEL_DIR / "reproduce.sh").read_text(),
        (BENCH_MODEL_DIR / "NOTES.md").read_text(),
    )
    assert text == BENCH_CARD.read_text()
