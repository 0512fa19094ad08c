"""The replay page in headless Chromium: the robot is drawn, and the force arrow is red at a
Red moment (and green, not red, at a Green one). Skipped only when no Chromium binary exists
(.ci/run installs Debian's chromium-headless-shell)."""

import numpy as np
import pytest

from teleop.view import ReplayRecorder, ViewConfig
from teleop.view.chromium import find_chromium, screenshot
from teleop.view.demo import SyntheticRun

pytestmark = pytest.mark.skipif(
    find_chromium() is None,
    reason="no Chromium binary (apt-get install chromium-headless-shell; .ci/run does)",
)
SECONDS = 2.0
RED_T = SECONDS / 2  # the right force peaks at 5.4 N: Red
GREEN_T = 0.2  # the right force is ~0.5 N: Green
SIZE = (900, 640)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    cfg = ViewConfig(replay_rate_hz=20.0, tissue_rate_hz=5.0)
    rec = ReplayRecorder(out, config=cfg, html_path=out / "replay.html")
    for state in SyntheticRun(seconds=SECONDS).ticks():
        rec.on_tick(state)
    rec.close()
    return out / "replay.html"


def shot(page, fragment):
    import cv2

    png = screenshot(page, page.with_name(f"{fragment.replace('&', '_')}.png"), fragment, SIZE)
    return cv2.imread(str(png))[:, :, ::-1].astype(int)  # RGB


def red(img):
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((r > 150) & (g < 70) & (b < 70)).sum())


def green(img):
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((g > 120) & (r < 110) & (b < 110) & (g > r + 40)).sum())


def test_robot_is_drawn_and_the_arrow_is_red_at_a_red_moment(page):
    full = shot(page, f"t={RED_T}&panel=0")
    no_robot = shot(page, f"t={RED_T}&panel=0&hide=robot")
    no_cue = shot(page, f"t={RED_T}&panel=0&hide=cue")
    at_green = shot(page, f"t={GREEN_T}&panel=0")
    changed = (np.abs(full - no_robot).sum(axis=2) > 40).mean()
    assert changed > 0.008, f"the robot covers {changed:.1%} of the 3D pane"  # ~2 % drawn
    assert red(full) > 300, "no red arrow at the Red moment"
    assert red(no_cue) < 20, "red pixels that are not the cue"
    assert red(at_green) < 20 and green(at_green) > 100, "the arrow is not green at Green"


def test_panel_shows_the_state_of_the_moment(page):
    img = shot(page, f"t={RED_T}")
    pane_w = SIZE[0] - 440
    assert red(img[:, :pane_w]) > 200  # the 3D pane still shows the red arrow
    assert red(img[:, pane_w:]) > 20  # the panel's band chip and the plot's red dots
