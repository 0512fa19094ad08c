"""The view wired into the loop's commands: `silsim run --viz --html`, `silsim replay` of its
folder, and the session report linking each run's replay."""

import json
import subprocess
import sys

import numpy as np

from teleop.view import load_replay


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "teleop.cli", *args], capture_output=True, text=True, timeout=600
    )


def test_run_with_viz_and_html_writes_a_replay(tmp_path):
    out = tmp_path / "run"
    r = run_cli(
        "run", "overload", "--estimator", "oracle", "--seconds", "1.0",
        "--out", str(out), "--html", str(out / "replay.html"), "--viz", "--json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)  # stdout holds the JSON only
    assert summary["replay"] == str(out / "replay.npz")
    assert "live view at http://127.0.0.1:" in r.stderr
    d = load_replay(out)
    n_trace = sum(1 for _ in open(out / "trace.csv")) - 1
    assert len(d.tick_t_s) == n_trace  # one recorded tick per trace row
    faces = np.asarray(d.tissue_faces)
    assert d.tissue_vertices_m.shape[1] == faces.max() + 1 and len(d.frames_jpeg) >= 5
    np.testing.assert_allclose(d.tick_t_s, np.loadtxt(out / "trace.csv", delimiter=",",
                                                     skiprows=1, usecols=0))  # fmt: skip
    assert (out / "replay.html").stat().st_size < 20e6
    again = run_cli("replay", str(out), "--html", str(tmp_path / "again.html"), "--json")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["display_samples"] == len(d.t_s)


def test_run_with_a_bad_html_name_fails_before_running(tmp_path):
    r = run_cli("run", "--estimator", "oracle", "--seconds", "0.5", "--out", str(tmp_path / "o"),
                "--html", str(tmp_path / "page.txt"))  # fmt: skip
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and ".html" in r.stderr
    assert not (tmp_path / "o" / "summary.json").exists()
    (tmp_path / "a_file").write_text("kept")  # a page under a file: refused before the run too
    r = run_cli("run", "--estimator", "oracle", "--seconds", "0.5", "--out", str(tmp_path / "o"),
                "--html", str(tmp_path / "a_file" / "page.html"))  # fmt: skip
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "o" / "summary.json").exists()


def test_session_report_links_each_runs_replay(tmp_path):
    out = tmp_path / "session"
    r = run_cli("session", "indentation", "--trainee", "careful", "--estimator", "oracle",
                "--seconds", "1.0", "--out", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    report = (out / "report.html").read_text()
    assert "href='indentation/replay.html'" in report
    assert (out / "indentation" / "replay.html").is_file()
