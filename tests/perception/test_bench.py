"""`silsim bench perception` prints one JSON object with per-stage latencies."""

import json

from teleop.cli import main as silsim


def test_bench_json(capsys):
    rc = silsim(
        [
            "bench",
            "perception",
            "--json",
            "--sizes",
            "64",
            "--repeats",
            "3",
            "--frame-px",
            "96",
            "--threads",
            "1",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["results"]
    # the shipped model at 64 px: dropout drawn only if its calibrated sigma reads it
    from perception.model.checkpoint import load_checkpoint
    from perception.runtime.calibrated import CalibratedUncertainty
    from perception.runtime.shipped import SHIPPED_CHECKPOINT

    ck = load_checkpoint(SHIPPED_CHECKPOINT)
    reads = CalibratedUncertainty.from_payload(ck.uncertainty).reads_mc_sigma
    draws = ck.mc_samples if reads else 0
    assert [(r["size_px"], r["backend"]) for r in rows] == [(64, "torch"), (64, "onnx")]
    for r in rows:
        assert 0 < r["preprocess_ms"] < r["median_ms"] <= r["p95_ms"]
        assert r["network_ms"] > 0 and r["head_mc_ms"] > 0 and r["mc_samples"] == draws
        assert 0 < r["two_tips_median_ms"] <= r["two_tips_p95_ms"]  # both tips, one batch
    assert silsim(["bench", "perception", "--sizes", "12x"]) == 2
