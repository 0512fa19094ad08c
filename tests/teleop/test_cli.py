"""The silsim entry point: help on every subcommand, one-line user errors, exit codes."""

import os
import subprocess
import sys

import pytest

from teleop import cli


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "teleop.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_top_level_help_lists_every_subcommand():
    result = run_cli("--help")
    assert result.returncode == 0
    for name in [*cli.COMMANDS, "bench"]:
        assert name in result.stdout


@pytest.mark.parametrize("name", sorted(cli.COMMANDS))
def test_every_subcommand_has_help(name):
    result = run_cli(name, "--help")
    assert result.returncode == 0, result.stderr
    assert "usage: silsim" in result.stdout


@pytest.mark.parametrize("name", sorted(cli.BENCHES))
def test_every_bench_has_help(name):
    result = run_cli("bench", name, "--help")
    assert result.returncode == 0, result.stderr
    assert "usage: silsim bench" in result.stdout


def test_unknown_subcommand_exits_2_without_traceback():
    result = run_cli("no-such-command")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "invalid choice" in result.stderr


def test_a_bench_dataset_renders_headless_with_no_gl_backend_set(tmp_path):
    # `silsim dataset` imports mujoco (perception.data.projection) while building its parser:
    # without the headless default set before that import it picked GLFW, which cannot render
    # without a display
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    out = tmp_path / "bench"
    result = subprocess.run(
        [sys.executable, "-m", "teleop.cli", "dataset", "--out", str(out), "--sequences", "1",
         "--size", "32", "--protocol", "tiny"],
        capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert len((out / "labels.csv").read_text().splitlines()) > 10
