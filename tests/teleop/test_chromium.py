"""The screenshot helper's failure paths: a browser that hangs is killed with every process
it started and tried again afresh, and when every try fails the error says so in one line."""

import time

import pytest

from teleop.view.chromium import screenshot
from teleop.view.errors import InvalidViewOption, ViewerUnavailable


def _alive(pid: int) -> bool:
    """Running (a zombie waiting for a reaper counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):  # gone before, or while, it was read
        return False


def test_a_hung_browser_is_killed_with_its_children(tmp_path, monkeypatch):
    """A wrapper script that starts a long-lived child (as chromium's zygote and renderers
    are) and then hangs: after the timeout neither is left running."""
    child_pid = tmp_path / "child.pid"
    fake = tmp_path / "fake-chromium"
    fake.write_text(f"#!/bin/sh\nsleep 300 &\necho $! >> {child_pid}\nsleep 300\n")
    fake.chmod(0o755)
    monkeypatch.setenv("SILSIM_CHROMIUM", str(fake))
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    t0 = time.monotonic()
    with pytest.raises(ViewerUnavailable, match=r"did not finish in 1 s, 3 tries \(each killed"):
        screenshot(page, tmp_path / "out.png", timeout_s=1.0)
    assert time.monotonic() - t0 < 30  # it did not wait for the children's 300 s
    pids = [int(x) for x in child_pid.read_text().split()]
    assert len(pids) == 3  # tried three times
    for _ in range(50):  # SIGKILL is delivered asynchronously
        if not any(_alive(pid) for pid in pids):
            break
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in pids)


def test_a_try_that_hangs_is_followed_by_a_fresh_one(tmp_path, monkeypatch):
    """The first run hangs (as headless Chromium's virtual time now and then never runs out);
    the second writes the screenshot, and that is what comes back."""
    runs = tmp_path / "runs"
    fake = tmp_path / "fake-chromium"
    fake.write_text(
        "#!/bin/sh\n"
        f"echo run >> {runs}\n"
        f'[ "$(wc -l < {runs})" -eq 1 ] && exec sleep 300\n'
        'for a in "$@"; do case "$a" in --screenshot=*) echo png > "${a#--screenshot=}";; esac\n'
        "done\n"
    )
    fake.chmod(0o755)
    monkeypatch.setenv("SILSIM_CHROMIUM", str(fake))
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    png = screenshot(page, tmp_path / "out.png", timeout_s=1.0)
    assert png.read_text() == "png\n" and len(runs.read_text().split()) == 2


def test_tries_below_one_are_refused(tmp_path):
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    with pytest.raises(InvalidViewOption, match="tries"):
        screenshot(page, tmp_path / "out.png", tries=0)


def test_a_browser_that_exits_with_an_error_is_reported_with_its_last_lines(tmp_path, monkeypatch):
    fake = tmp_path / "fake-chromium"
    fake.write_text("#!/bin/sh\necho 'first' >&2\necho 'no display, no luck' >&2\nexit 3\n")
    fake.chmod(0o755)
    monkeypatch.setenv("SILSIM_CHROMIUM", str(fake))
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    with pytest.raises(ViewerUnavailable, match=r"exited 3: first \| no display, no luck"):
        screenshot(page, tmp_path / "out.png")
