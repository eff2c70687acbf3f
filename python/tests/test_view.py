"""The live 3-D view (contikin.view) in a real headless browser: Debian's chromium driven by
Playwright (no browser download). Skipped, saying why, where either is missing; `make test`
installs both."""

import contextlib
import re
import shutil
import socket
import time
from pathlib import Path

import numpy as np
import pytest

import contikin

viser = pytest.importorskip("viser", reason="the view needs viser: pip install 'contikin[view]'")
playwright = pytest.importorskip("playwright.sync_api", reason="the browser tests need playwright")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None:
    pytest.skip("no chromium on this machine (apt-get install chromium; make test installs it)", allow_module_level=True)

from contikin.live_view import Viewer  # noqa: E402


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def browser():
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True,
                              args=["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"])
        yield b
        b.close()


@contextlib.contextmanager
def serving(robot):
    """A viewer of ``robot`` on a free port, closed afterwards."""
    viewer = Viewer(robot, port=free_port())
    try:
        yield viewer
    finally:
        viewer.close()


def open_page(browser, viewer):
    page = browser.new_page(viewport={"width": 1200, "height": 800}, accept_downloads=True)
    page.goto(viewer.url)
    page.wait_for_selector("canvas", timeout=30_000)
    for label in ("servo 1", "theta 1", "target_mm"):
        page.get_by_text(label, exact=True).wait_for(timeout=30_000)
    return page


def inputs(page, label):
    """The visible inputs of the row a label names (a slider's own input is hidden; viser
    breaks labels at underscores with <wbr>, which the text match ignores)."""
    row = page.get_by_text(label, exact=True).locator("xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]")
    return row.locator("input:not([type=hidden])")


def number_input(page, label):
    """The number box beside a labelled slider."""
    return inputs(page, label).last


def wait_for(condition, timeout=10.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False


def test_a_servo_slider_moves_the_drawn_tip_to_where_the_model_puts_it(browser):
    robot = contikin.Robot.paper()
    with serving(robot) as viewer:
        page = open_page(browser, viewer)
        straight = viewer.drawn_tip_mm.copy()
        box = number_input(page, "servo 1")
        box.fill("110")
        box.press("Enter")
        angles = np.array([110.0, 90, 90, 90, 90, 90])
        expected = robot.position(robot.config_from_servo_angles(angles))
        assert wait_for(lambda: np.allclose(viewer.drawn_tip_mm, expected, atol=1e-6)), viewer.drawn_tip_mm
        assert np.linalg.norm(expected - straight) > 5.0
        # The configuration sliders followed: theta 1 is the model's.
        q = robot.config_from_servo_angles(angles)
        assert float(number_input(page, "theta 1").input_value()) == pytest.approx(q[1], abs=2e-3)
        # The slider itself, from the keyboard: servo 2 to the bottom of its range.
        thumb = page.get_by_text("servo 2", exact=True).locator(
            "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]").get_by_role("slider")
        thumb.focus()
        thumb.press("Home")
        angles = np.array([110.0, 0.0, 90, 90, 90, 90])
        expected = robot.position(robot.config_from_servo_angles(angles))
        assert wait_for(lambda: np.allclose(viewer.drawn_tip_mm, expected, atol=1e-6)), viewer.drawn_tip_mm


def type_target(page, viewer, boxes, target_mm):
    """Types a target into its three boxes and waits until the server holds all three: each box
    reaches the server on its own message, and a click sent before the last one arrives solves
    for a target half typed (CI saw [900, 0, 240] solved for [900, 0, 0])."""
    for box, value in zip(boxes.all()[:3], target_mm):
        box.fill(str(value))
        box.press("Enter")
    assert wait_for(lambda: np.allclose(viewer._target_in.value, target_mm)), viewer._target_in.value


def test_setting_the_target_shows_the_servo_angles_ik_returns(browser):
    robot = contikin.Robot.paper()
    with serving(robot) as viewer:
        page = open_page(browser, viewer)
        target = [120.0, 60.0, 240.0]
        boxes = inputs(page, "target_mm")
        assert boxes.count() == 3
        type_target(page, viewer, boxes, target)
        page.get_by_role("button", name="Solve for the target").click()
        expected = robot.servo_angles(robot.ik(target).q)
        shown = f"servo angles (deg): {', '.join(f'{a:.1f}' for a in expected)}"
        page.get_by_text(shown).wait_for(timeout=10_000)
        np.testing.assert_allclose(viewer.drawn_tip_mm, target, atol=1e-6)
        # An unreachable target is said in the page, and the robot stays.
        type_target(page, viewer, boxes, [900.0, 0.0, 0.0])
        page.get_by_role("button", name="Solve for the target").click()
        page.get_by_text(re.compile(r"Error: target \[900\.0, 0\.0, 0\.0\] mm")).wait_for(timeout=10_000)
        np.testing.assert_allclose(viewer.drawn_tip_mm, target, atol=1e-6)


def test_the_loaded_shape_and_tensions_are_shown_for_a_robot_with_a_backbone(browser):
    robot = contikin.Robot.tdcr_modeling()
    with serving(robot) as viewer:
        page = open_page(browser, viewer)
        viewer.set_loads(tip_force_n=[0.0, 0.0, -0.2])
        viewer.set_configuration([0.0, 1.0, 0.0, 0.5])
        held = robot.statics(servo_angles_deg=robot.servo_angles([0.0, 1.0, 0.0, 0.5]),
                             loads={"tip_force_n": [0.0, 0.0, -0.2]})
        np.testing.assert_allclose(viewer.drawn_loaded_tip_mm, held.tip_mm, atol=1e-6)
        miss = float(np.linalg.norm(held.tip_mm - robot.position([0.0, 1.0, 0.0, 0.5])))
        page.get_by_text(re.compile(rf"{miss:.1f} mm from the CC tip")).wait_for(timeout=10_000)
        page.get_by_text(re.compile(r"tensions \(N\): .*slack")).wait_for(timeout=10_000)


def test_a_screenshot_shows_the_robot(browser, tmp_path):
    with serving(contikin.Robot.paper()) as viewer:
        viewer.set_configuration([0.0, 1.2, 3.0, 1.0])
        page = open_page(browser, viewer)
        time.sleep(1.0)
        shot = page.screenshot(path=str(tmp_path / "view.png"), clip={"x": 0, "y": 0, "width": 850, "height": 800})
        blank = browser.new_page(viewport={"width": 1200, "height": 800})
        blank.set_content("<html><body style='background: white'></body></html>")
        empty = blank.screenshot(clip={"x": 0, "y": 0, "width": 850, "height": 800})
        from io import BytesIO

        from PIL import Image

        drawn = np.asarray(Image.open(BytesIO(shot)).convert("L"), dtype=float)
        white = np.asarray(Image.open(BytesIO(empty)).convert("L"), dtype=float)
        changed = np.abs(drawn - white) > 40
        assert changed.mean() > 0.002, changed.mean()  # the robot, the grid and the frame
        # The page's own screenshot button downloads a PNG of the render.
        with page.expect_download(timeout=30_000) as download:
            page.get_by_role("button", name="Screenshot (PNG)").click()
        image = Image.open(download.value.path())
        with image:
            assert image.format == "PNG" and image.size == (960, 720)
            rendered = np.asarray(image.convert("L"), dtype=float)
        assert rendered.std() > 5.0  # not one flat colour


def test_a_trajectory_csv_plays_and_scrubs_and_robot_files_load_and_save(browser, tmp_path):
    robot = contikin.Robot.paper()
    with serving(robot) as viewer:
        page = open_page(browser, viewer)
        # The file as the command line writes it: the Fig. 8 line in 3 points.
        import subprocess
        import sys

        csv_file = tmp_path / "path.csv"
        made = subprocess.run([sys.executable, "-m", "contikin.cli", "trajectory", "line", "--start", "201", "139",
                               "104", "--end", "228", "-68", "104", "--n", "3", "--csv", str(csv_file)],
                              capture_output=True, text=True, timeout=60)
        assert made.returncode == 0, made.stderr
        path = robot.solve_trajectory(contikin.line([201, 139, 104], [228, -68, 104], 3))
        page.get_by_text("Trajectory", exact=True).click()
        with page.expect_file_chooser() as chooser:
            page.get_by_role("button", name="Load CSV (contikin trajectory --csv)").click()
        chooser.value.set_files(str(csv_file))
        assert wait_for(lambda: viewer.trajectory is not None and len(viewer.trajectory) == 3)
        assert wait_for(lambda: np.allclose(viewer.drawn_tip_mm, [201, 139, 104], atol=1e-6)), viewer.drawn_tip_mm
        box = number_input(page, "row")
        box.fill("2")
        box.press("Enter")
        assert wait_for(lambda: np.allclose(viewer.drawn_tip_mm, [228, -68, 104], atol=1e-6))
        # Back to the start, then play: it runs to the end and stops.
        box.fill("0")
        box.press("Enter")
        assert wait_for(lambda: np.allclose(viewer.drawn_tip_mm, [201, 139, 104], atol=1e-6))
        page.get_by_text("play (50 rows/s)", exact=True).locator(
            "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]").get_by_role("checkbox").click()
        assert wait_for(lambda: viewer.row == 2 and not viewer._play_in.value)
        assert np.allclose(viewer.drawn_tip_mm, [228, -68, 104], atol=1e-6)
        # The commands of the whole path, as contikin play reads them.
        with page.expect_download(timeout=30_000) as download:
            page.get_by_role("button", name="Export commands (CSV for servo-link play)").click()
        rows = Path(download.value.path()).read_text().splitlines()
        assert rows[0].startswith("t_s,servo1_deg") and len(rows) == 4
        np.testing.assert_allclose([float(v) for v in rows[3].split(",")[1:]], path.servo_angles_deg[2], atol=1e-3)
        # A robot file loaded from disk replaces the robot; a bad one is an error in the page.
        page.get_by_text("Robot file", exact=True).click()
        mine = tmp_path / "mine.toml"
        mine.write_text(contikin.Robot.tdcr_modeling().to_toml())
        with page.expect_file_chooser() as chooser:
            page.get_by_role("button", name="Load robot file (.toml)").click()
        chooser.value.set_files(str(mine))
        assert wait_for(lambda: viewer.robot.to_toml() == contikin.Robot.tdcr_modeling().to_toml())
        page.get_by_text(re.compile(r"tensions \(N\)")).wait_for(timeout=10_000)
        with page.expect_download(timeout=30_000) as download:
            page.get_by_role("button", name="Save robot file").click()
        saved = Path(download.value.path()).read_text()
        assert contikin.Robot.from_toml(saved).to_toml() == viewer.robot.to_toml()
        broken = tmp_path / "broken.toml"
        broken.write_text("[[segments]]\nlength_mm = -1\n")
        with page.expect_file_chooser() as chooser:
            page.get_by_role("button", name="Load robot file (.toml)").click()
        chooser.value.set_files(str(broken))
        page.get_by_text(re.compile(r"Error: ")).wait_for(timeout=10_000)
        assert viewer.robot.to_toml() == contikin.Robot.tdcr_modeling().to_toml()


def test_the_command_line_serves_the_page_on_localhost_and_stops_on_ctrl_c():
    import signal
    import subprocess
    import sys
    import urllib.request

    port = free_port()
    with subprocess.Popen([sys.executable, "-m", "contikin.cli", "view", "--port", str(port)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        line = ""
        deadline = time.time() + 60
        while "open http://localhost" not in line and time.time() < deadline:
            line = p.stdout.readline()
        assert f"open http://localhost:{port}" in line, line
        page = urllib.request.urlopen(f"http://127.0.0.1:{port}", timeout=10).read().decode()
        assert "<html" in page.lower()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    assert p.returncode == 0 and "Traceback" not in err, err


@pytest.mark.parametrize("args, needle", [
    (["--port", "0"], "--port"),
    (["--port", "70000"], "[1, 65535]"),
    (["--robot", "missing.toml"], "cannot read robot file"),
])
def test_the_command_line_refuses_bad_input_in_one_line(args, needle):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "contikin.cli", "view", *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_without_the_extra_the_view_says_which_it_needs(monkeypatch):
    import sys

    from contikin.live_view import EXTRA

    monkeypatch.setitem(sys.modules, "viser", None)
    with pytest.raises(ImportError, match=r'pip install "contikin\[view\]"'):
        Viewer(contikin.Robot.paper(), port=free_port())
    assert "view" in EXTRA
