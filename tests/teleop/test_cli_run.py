"""`silsim run`, `session`, `sweep`, `bench run` on the command line: JSON output, and every
kind of bad input exits 2 with one line naming the valid choices, nothing half-written."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from teleop import cli


def silsim(capsys, *args):
    code = cli.main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_run_defaults_to_traction_on_the_shipped_cnn(capsys, tmp_path):
    code, out, _err = silsim(capsys, "run", "--seconds", "0.4", "--json", "--out", str(tmp_path))
    assert code == 0
    s = json.loads(out)  # one JSON object, nothing else on stdout
    assert s["scenario"] == "traction" and s["estimator"] == "cnn" and s["seed"] == 0
    assert s["frames_rendered"] == 3 and s["estimates"] == 6  # every 10th frame, 2 tips
    assert (tmp_path / "summary.json").is_file() and (tmp_path / "trace.csv").is_file()


def test_run_prints_a_short_human_summary(capsys):
    code, out, _ = silsim(capsys, "run", "indentation", "--estimator", "oracle", "--seconds", "0.3")
    assert code == 0 and out.startswith("indentation (oracle, seed 0)") and out.count("\n") <= 6


BAD = [
    (("run", "no_such", "--estimator", "oracle"), "traction"),
    (("run", "{broken}", "--estimator", "oracle"), "not valid TOML"),
    (("run", "traction", "--estimator", "oracle", "--seconds", "-1"), "seconds"),
    (("run", "traction", "--model", "{missing}"), "missing.pt"),
    (("run", "traction", "--estimator", "oracle", "--seed", "-3"), "seed"),
    (("session", "overload", "--trainee", "sloppy", "--estimator", "oracle"), "careful, careless"),
    (("session", "no_such", "--trainee", "careful", "--estimator", "oracle"), "traction"),
    (("sweep", "--trainees", "sloppy"), "careless"),
    (("sweep", "--estimators", "magic"), "cnn, oracle"),
    (("sweep", "--seeds", "x"), "--seeds"),
    (("sweep", "--ray", "127.0.0.1:1", "--seconds", "0.2"), "auto"),
]


@pytest.mark.parametrize(("args", "needle"), BAD)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, args, needle):
    broken = tmp_path / "broken.toml"
    broken.write_text("name = [unclosed\n")
    args = [a.format(broken=broken, missing=tmp_path / "missing.pt") for a in args]
    out_dir = tmp_path / "out"
    code, out, err = silsim(capsys, *args, "--out", str(out_dir))
    assert code == 2, err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
    assert out == ""
    assert not out_dir.exists()  # no folder made for a run that never ran


def test_a_run_refused_after_its_checks_leaves_no_folder(capsys, tmp_path):
    """An unreachable start is found only when the loop is built, after --out was checked:
    the folder is made when the files are written, so none is left behind."""
    toml = (Path(__file__).parents[2] / "teleop" / "scenarios" / "traction.toml").read_text()
    bad = tmp_path / "unreachable.toml"
    bad.write_text(toml.replace("tip_right_m = [0.003, -0.003, -0.119]",
                                "tip_right_m = [0.5, 0.5, -0.9]"))  # fmt: skip
    out_dir = tmp_path / "new" / "out"
    code, _, err = silsim(capsys, "run", str(bad), "--estimator", "oracle", "--out", str(out_dir))
    assert code == 2 and "[start]" in err and "Traceback" not in err
    assert not (tmp_path / "new").exists()
    code, _, err = silsim(capsys, "run", "traction", "--estimator", "oracle", "--seconds", "0.2",
                          "--out", str(tmp_path / "made" / "out"))  # fmt: skip
    assert code == 0  # a folder that can be made is made, parents too, when written
    assert (tmp_path / "made" / "out" / "summary.json").is_file()


def test_out_that_is_a_file_is_refused(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = silsim(capsys, "run", "traction", "--estimator", "oracle", "--out", str(f))
    assert code == 2 and "not a folder" in err
    code, _, err = silsim(capsys, "run", "traction", "--estimator", "oracle", "--out",
                          str(f / "sub"))  # fmt: skip
    assert code == 2 and "cannot be created" in err and "not a folder" in err


def test_run_help_and_no_traceback_from_a_subprocess(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "teleop.cli", "run", "nope", "--estimator", "oracle"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.startswith("silsim run: unknown scenario 'nope'")


def test_bench_run_json(capsys):
    code, out, _ = silsim(
        capsys, "bench", "run", "--estimator", "oracle", "--seconds", "0.3", "--reps", "1",
        "--json",
    )  # fmt: skip
    r = json.loads(out)
    assert code == 0 and r["reps"] == 1 and r["bare_wall_s"][0] > 0
    assert set(r) >= {"overhead_fraction", "glue_fraction", "real_time_factor_loop"}
