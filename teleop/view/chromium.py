"""Screenshots of a replay page with headless Chromium (Debian's `chromium-headless-shell` or
`chromium`; `SILSIM_CHROMIUM` names another binary). Used by the tests and for docs/replay.png.

WebGL runs on Chromium's software rasteriser (SwiftShader), so this needs no GPU or display.
The network is cut (names resolve to nothing, other hosts go to a dead proxy): a page that
renders here needs nothing from outside.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

from teleop.view.errors import InvalidViewOption, ViewerUnavailable

__all__ = ["CHROMIUM_FLAGS", "CHROMIUM_NAMES", "find_chromium", "screenshot"]

CHROMIUM_NAMES: tuple[str, ...] = (
    "chromium-headless-shell",
    "chromium",
    "chromium-browser",
    "chrome-headless-shell",
    "google-chrome",
)
CHROMIUM_FLAGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",  # software WebGL: the page is our own, offline
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


_LOOPBACK = "http://127.0.0.1:"


def find_chromium() -> str | None:
    """The Chromium binary to use, or None when there is none."""
    env = os.environ.get("SILSIM_CHROMIUM")
    if env:
        return env if shutil.which(env) or Path(env).is_file() else None
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(
    page: Path | str,
    png: Path | str,
    fragment: str = "",
    size_px: tuple[int, int] = (1400, 800),
    budget_ms: int = 5000,
    timeout_s: float = 120.0,
    tries: int = 3,
) -> Path:
    """Load `page` (a local HTML file, or a loopback URL such as the live view's;
    `fragment` after `#`, e.g. "t=4.2&panel=0"), let it run `budget_ms` of virtual time,
    write the screenshot to `png`. Raises ViewerUnavailable when there is no Chromium or it
    fails.

    A try that runs past `timeout_s` is killed and the next one starts afresh: now and then
    the virtual time budget never runs out and headless Chromium waits for ever, writing
    nothing (measured on the live view's page: 7 of ~480 runs hung, 1-3 % from one session
    to the next, each of the others a few seconds; a known headless behaviour with virtual
    time; in 182 runs with a second try, all 5 that hung came back from it)."""
    png = Path(png).resolve()
    if isinstance(page, str) and page.startswith(_LOOPBACK):
        url = page
    else:
        page = Path(page).resolve()
        if not page.is_file():
            raise InvalidViewOption("page", str(page), f"an existing HTML file or {_LOOPBACK}...")
        url = page.as_uri()
    w, h = size_px
    if not (64 <= w <= 4096 and 64 <= h <= 4096):
        raise InvalidViewOption("size_px", size_px, "two ints in [64, 4096]")
    url += f"#{fragment}" if fragment else ""
    if tries < 1:
        raise InvalidViewOption("tries", tries, "an int >= 1")
    binary = find_chromium()  # after the options: a bad one is reported with or without it
    if binary is None:
        raise ViewerUnavailable(
            f"no Chromium found (tried {', '.join(CHROMIUM_NAMES)}; apt-get install "
            "chromium-headless-shell, or set SILSIM_CHROMIUM)"
        )
    png.parent.mkdir(parents=True, exist_ok=True)
    if png.exists():
        png.unlink()
    for _ in range(tries):
        with tempfile.TemporaryDirectory(prefix="silsim-chromium-") as profile:
            cmd = [
                binary,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={w},{h}",
                f"--virtual-time-budget={budget_ms}",
                f"--screenshot={png}",
                # offline: no name resolves and every non-loopback request goes to a dead proxy
                "--proxy-server=http://127.0.0.1:9",
                "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
                url,
            ]
            result = _run_browser(cmd, timeout_s)
        if result is not None:
            break
    else:
        raise ViewerUnavailable(
            f"{binary} did not finish in {timeout_s:g} s, {tries} tries (each killed with its "
            "child processes)"
        )
    returncode, output = result
    if returncode != 0 or not png.is_file():
        tail = output.strip().splitlines()[-3:]
        raise ViewerUnavailable(f"{binary} exited {returncode}: {' | '.join(tail)}")
    return png


def _run_browser(cmd: list[str], timeout_s: float) -> tuple[int, str] | None:
    """(exit status, stderr or else stdout) of the browser run in a session of its own, or
    None when it ran past `timeout_s`.

    On a timeout the whole session is killed: the binary may be a wrapper script, and the
    browser's zygote, GPU and renderer processes outlive a kill of the first process alone
    (measured: a hung run left seven chromium processes behind)."""
    try:
        proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
    except OSError as exc:
        raise ViewerUnavailable(f"{cmd[0]} failed: {exc}") from exc
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return None
    finally:
        if proc.poll() is None:  # interrupted (Ctrl-C): leave no browser behind
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, err or out
