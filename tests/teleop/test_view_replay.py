"""The replay: the recorder's replay.npz (what a run saves), the page it becomes, and
`silsim replay OUT_DIR --html FILE`."""

import json
import subprocess
import sys

import numpy as np
import pytest

from robot.sim.render import Frame
from robot.sim.tissue import TissueConfig, graded_axis_m
from teleop.view import (
    REPLAY_NAME,
    InvalidViewOption,
    ReplayFormatError,
    ReplayNotFound,
    ReplayRecorder,
    ViewConfig,
    load_replay,
    write_page,
)
from teleop.view.demo import SyntheticRun

N_VERTS = len(graded_axis_m(TissueConfig())) ** 2
CFG = ViewConfig(replay_rate_hz=20.0, tissue_rate_hz=5.0, frame_rate_hz=4.0)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    rec = ReplayRecorder(out, config=CFG, html_path=out / "replay.html", title="synthetic")
    rng = np.random.default_rng(0)
    for state in SyntheticRun(seconds=2.0, control_rate_hz=50.0).ticks():
        rec.on_tick(state)
        rec.on_frame(Frame(rng.integers(0, 255, (300, 200, 3), dtype=np.uint8), state.t_s, 0))
    rec.close()
    return out, rec


def test_recorder_keeps_display_rate_ticks_frames_and_events(recorded):
    out, rec = recorded
    d = load_replay(out)
    assert (out / REPLAY_NAME).is_file() and not list(out.glob("*.part"))
    assert len(d.tick_t_s) == 101  # every tick
    gaps = np.diff(d.t_s[:-1])  # display samples at 20 Hz, on the 50 Hz ticks
    assert gaps.max() <= 1 / 20.0 + 0.02 + 1e-9 and np.mean(gaps) == pytest.approx(0.05, rel=0.03)
    assert d.t_s[-1] == pytest.approx(2.0)  # the last state is kept too
    assert d.q.shape == (len(d.t_s), rec.data.q.shape[1])
    assert d.tissue_vertices_m.dtype == np.float32 and d.tissue_vertices_m.shape[1:] == (N_VERTS, 3)
    np.testing.assert_allclose(d.tick_t_s[d.display_tick], d.t_s)
    assert len(d.frames_jpeg) == 9 and d.frames_jpeg[0][:2] == b"\xff\xd8"  # 4 Hz, JPEG
    assert list(d.event_text) == ["clamp: right tip target clamped to the workspace"]
    assert d.event_t_s[0] == pytest.approx(0.5)
    mid = d.display_state(20)
    assert mid.instruments["right"].band == "red" and mid.instruments["right"].withheld
    assert d.series["left_band"].dtype == np.int8


def test_page_is_self_contained_and_names_the_run(recorded):
    out, rec = recorded
    html = (out / "replay.html").read_text()
    assert rec.page_bytes == (out / "replay.html").stat().st_size
    assert "MeshCat.Viewer" in html and "SILSIM_RUN" in html and '"title":"synthetic"' in html
    # offline: no external script, style or image
    for needle in ("<script src", "<link ", 'src="http', "url(http"):
        assert needle not in html
    assert html.count("data:image/jpeg;base64,") == 1  # the panel's prefix; frames are data


def test_page_of_a_single_tick(tmp_path):
    rec = ReplayRecorder(tmp_path, config=CFG)
    rec.on_tick(next(iter(SyntheticRun(seconds=0.2).ticks())))
    rec.close()
    info = write_page(load_replay(tmp_path), tmp_path / "one.html")
    assert info.display_samples == 1 and info.bytes > 500_000  # meshcat's viewer is inside


def test_recorder_without_ticks_writes_nothing(tmp_path):
    ReplayRecorder(tmp_path).close()
    assert not (tmp_path / REPLAY_NAME).exists()


def test_recorder_rejects_a_band_outside_the_contract(tmp_path):
    state = next(iter(SyntheticRun(seconds=0.2).ticks()))
    bad = dict(state.instruments, left=state.instruments["left"]._replace(band="blue"))
    with pytest.raises(InvalidViewOption, match="band"):
        ReplayRecorder(tmp_path).on_tick(state._replace(instruments=bad))


def test_replay_errors(tmp_path):
    with pytest.raises(ReplayNotFound, match="silsim run"):
        load_replay(tmp_path)
    np.savez(tmp_path / REPLAY_NAME, t_s=np.zeros(2))
    with pytest.raises(ReplayFormatError, match="missing") as err:
        load_replay(tmp_path)
    assert "tissue_faces" in err.value.expected
    (tmp_path / "x.npz").write_text("not a zip")
    with pytest.raises(ReplayFormatError, match="readable"):
        load_replay(tmp_path / "x.npz")
    whole = (tmp_path / REPLAY_NAME).read_bytes()
    (tmp_path / "cut.npz").write_bytes(whole[: len(whole) // 2])  # a copy cut short
    with pytest.raises(ReplayFormatError, match="readable"):
        load_replay(tmp_path / "cut.npz")


def test_page_path_must_be_html(recorded, tmp_path):
    with pytest.raises(InvalidViewOption, match="html"):
        write_page(load_replay(recorded[0]), tmp_path / "page.txt")
    (tmp_path / "a_file").write_text("kept")
    with pytest.raises(InvalidViewOption, match="is a folder"):  # a folder under a file
        write_page(load_replay(recorded[0]), tmp_path / "a_file" / "deeper" / "page.html")
    (tmp_path / "page.html").mkdir()
    with pytest.raises(InvalidViewOption, match="not a folder"):
        write_page(load_replay(recorded[0]), tmp_path / "page.html")
    assert (tmp_path / "a_file").read_text() == "kept"
    with pytest.raises(InvalidViewOption, match="too long"):  # a name the file system refuses
        write_page(load_replay(recorded[0]), tmp_path / ("x" * 300) / "page.html")
    (tmp_path / "gone").symlink_to(tmp_path / "nowhere")
    with pytest.raises(InvalidViewOption, match="is a folder"):  # under a broken link
        write_page(load_replay(recorded[0]), tmp_path / "gone" / "page.html")


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "teleop.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_cli_replay_writes_the_page(recorded, tmp_path):
    page = tmp_path / "again.html"
    r = run_cli("replay", str(recorded[0]), "--html", str(page), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["html"] == str(page) and out["bytes"] == page.stat().st_size
    assert out["duration_s"] == pytest.approx(2.0) and out["endoscope_frames"] == 9


def test_cli_replay_of_a_folder_without_replay_is_a_one_line_error(tmp_path):
    r = run_cli("replay", str(tmp_path), "--html", str(tmp_path / "p.html"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "no replay" in r.stderr
