"""Offline 3D animation: `simulate --animation` / `reproduce --animation` write a
self-contained Meshcat page, and headless Chromium draws the platform from it.

The browser test needs Debian's ``chromium`` (``make browser`` installs it as root;
``.ci/run`` does). Without it the test skips, except under CI (``CI`` set), where it
fails: there the browser must be installed.
"""

import base64
import os
import re
import shutil
import subprocess
import time

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest
from click.testing import CliRunner

from stewart_fapc.cli.app import main
from stewart_fapc.config import loader
from stewart_fapc.views import animation

DURATION = 0.3  # s
WINDOW = (800, 600)  # screenshot size, px
PLATFORM_PATH = b"/drake/visualizer/stewart_platform/"
# Hue ranges (matplotlib HSV, 0..1) of the SDF's saturated colours (model.COLOURS):
# payload orange (0.9, 0.55, 0.15), platform blue (0.15, 0.35, 0.7), joints red (0.8, 0.1, 0.1).
# The viewer's background and grid are grey (saturation ~ 0).
HUES = {"payload": (0.05, 0.14), "platform": (0.55, 0.70), "joints": (0.95, 0.03)}
# Minimum fraction of the window's pixels of each colour. Measured with the default camera at
# 800 x 600: payload 1.7 %, platform 0.8 %, joints 0.17 %; a blank page: 0 for all.
MIN_FRACTION = {"payload": 0.005, "platform": 0.002, "joints": 0.0003}


def run(args):
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return result


def commands(html: str) -> list[bytes]:
    """The viewer commands (msgpack) the page replays, decoded from its data: URLs."""
    return [base64.b64decode(b) for b in
            re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("simulate")
    result = run(["simulate", "--animation", "--no-figures", "--duration", str(DURATION),
                  "--out", str(out)])
    return out, result


def test_simulate_writes_a_self_contained_animation(simulated):
    out, result = simulated
    path = out / "animation.html"
    assert "animation.html" in result.output
    html = path.read_text(encoding="utf-8")
    assert html.lstrip().startswith("<!DOCTYPE html>")
    assert path.stat().st_size > 1_000_000  # the viewer's JavaScript is inlined
    assert not re.search(r"<script[^>]+src=", html), "the page must not load scripts from elsewhere"
    recorded = [c for c in commands(html) if b"set_animation" in c]
    assert len(recorded) == 1, "no (or several) recordings in the page"
    for body in [b"platform", b"base"] + [f"rod_{j}".encode() for j in range(1, 7)]:
        assert PLATFORM_PATH + body in recorded[0], body
    # The same run's results are written too, and no temporary file is left behind.
    assert {"metrics.json", "signals.npz", "scenario.yaml", "animation.html"} <= {
        p.name for p in out.iterdir()}
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_the_animated_run_is_the_saved_run(simulated):
    import json

    out, _ = simulated
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["duration_s"] == pytest.approx(DURATION)
    from stewart_fapc.cli.common import SIMULATE_DEFAULT_SCENARIO

    expected = loader.load_scenario(SIMULATE_DEFAULT_SCENARIO)  # what simulate runs by default
    assert (metrics["controller"], metrics["compensator"]) == (expected.controller,
                                                               expected.compensator)


def test_reproduce_animates_the_proposed_scheme(tmp_path, monkeypatch):
    # The reproduction itself is test_cli's; here only what --animation adds, so the
    # variant runs are stubbed out and the animated scenario is captured.
    from stewart_fapc.studies import reproduction

    monkeypatch.setattr(reproduction, "reproduce", lambda out_dir, **kwargs: {"claims": {}})
    animated = []
    write = animation.write_animation_html

    def capture(scenario, path, duration=None, **kwargs):
        animated.append((scenario, duration))
        return write(scenario, path, duration, **kwargs)

    monkeypatch.setattr(animation, "write_animation_html", capture)
    out = tmp_path / "reproduce"
    result = run(["reproduce", "--animation", "--duration", "0.2", "--scenario", "experiment-like",
                  "--preset", "paper", "--preset", "default", "--out", str(out)])
    assert "animation.html" in result.output
    [(scenario, duration)] = animated
    assert (scenario.controller, scenario.compensator, scenario.preset) == (
        "observer-smc", "fapc+rpc", "paper")
    assert scenario.sensors == loader.load_scenario("experiment-like").sensors
    assert duration == pytest.approx(0.2)
    assert [c for c in commands((out / "animation.html").read_text()) if b"set_animation" in c]


def test_the_reproduction_animates_its_own_run(tmp_path, monkeypatch):
    """reproduce(animation=path) replays its proposed-scheme run of the first scenario and
    preset: no second simulation."""
    from stewart_fapc.studies import reproduction

    def no_second_run(*args, **kwargs):
        raise AssertionError("the animation re-simulated the run")

    monkeypatch.setattr(animation, "write_animation_html", no_second_run)
    monkeypatch.setattr(animation, "record_run", no_second_run)
    replayed = []
    replay = animation.replay
    monkeypatch.setattr(animation, "replay", lambda result, *a, **k: (
        replayed.append(result), replay(result, *a, **k))[1])
    path = tmp_path / "animation.html"
    summary = reproduction.reproduce(tmp_path, duration=0.2, jobs=1, scenarios=("simulation",),
                                     presets=("paper", "default"), progress=False,
                                     cross_check=False, members=1, figures=False,
                                     animation=path)
    assert summary["animation"] == path
    [result] = replayed
    assert (result.scenario.controller, result.scenario.compensator,
            result.scenario.preset) == ("observer-smc", "fapc+rpc", "paper")
    assert result.times("control_force")[-1] < 0.2 + 1e-9
    assert [c for c in commands(path.read_text()) if b"set_animation" in c]


def test_record_run_on_a_given_meshcat_publishes_one_fresh_recording():
    meshcat = animation.start_meshcat()
    result, same = animation.record_run(loader.load_scenario(), 0.1, meshcat, camera=None)
    assert same is meshcat and result.times("control_force")[-1] < 0.1 + 1e-9
    first = [c for c in commands(meshcat.StaticHtml()) if b"set_animation" in c]
    animation.record_run(loader.load_scenario(), 0.1, meshcat, camera=None)
    second = [c for c in commands(meshcat.StaticHtml()) if b"set_animation" in c]
    assert len(first) == len(second) == 1 and len(second[0]) == pytest.approx(len(first[0]), rel=0.2)
    with pytest.raises(ValueError, match="frames_per_second"):
        animation.record_run(loader.load_scenario(), 0.1, meshcat, frames_per_second=0.0)


# ---- headless browser ----------------------------------------------------------------


def chromium_executable():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    message = ("Debian's chromium is not installed (run `make browser` as root, or "
               "`apt-get install chromium`)")
    if os.environ.get("CI"):
        pytest.fail(message + "; CI must install it (.ci/run)")
    pytest.skip(message)


def screenshot(html_path, png_path, tmp_path, attempts=3, timeout=60.0):
    """Headless Chromium screenshot of a local page. A hung browser is killed and retried."""
    browser = chromium_executable()
    errors = []
    for attempt in range(attempts):
        profile = tmp_path / f"profile-{attempt}"
        if png_path.exists():
            png_path.unlink()
        # No --virtual-time-budget: with Meshcat's render loop it hung in 3 of ~20 trials;
        # without it the page is drawn by the time the screenshot is taken (20 of 20).
        args = [browser, "--headless", "--no-sandbox", "--disable-gpu",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--enable-unsafe-swiftshader", f"--user-data-dir={profile}",
                f"--screenshot={png_path}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
                html_path.resolve().as_uri()]
        started = time.perf_counter()
        try:
            completed = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            errors.append(f"attempt {attempt + 1}: no screenshot after {timeout:g} s")
            continue
        if completed.returncode == 0 and png_path.exists():
            return time.perf_counter() - started
        errors.append(f"attempt {attempt + 1}: exit {completed.returncode}, "
                      f"stderr tail {completed.stderr[-500:]!r}")
    pytest.fail("chromium made no screenshot: " + "; ".join(errors))


def colour_fractions(png_path) -> dict:
    """Fraction of the image's pixels in each of HUES (saturation > 0.5, value > 0.25)."""
    rgb = matplotlib.image.imread(png_path)[..., :3]
    hsv = matplotlib.colors.rgb_to_hsv(rgb)
    saturated = (hsv[..., 1] > 0.5) & (hsv[..., 2] > 0.25)
    hue = hsv[..., 0]
    fractions = {}
    for name, (lo, hi) in HUES.items():
        in_range = (hue >= lo) | (hue <= hi) if lo > hi else (hue >= lo) & (hue <= hi)
        fractions[name] = float(np.mean(saturated & in_range))
    return fractions


def platform_drawn(fractions) -> bool:
    return all(fractions[name] >= MIN_FRACTION[name] for name in MIN_FRACTION)


def test_headless_chromium_draws_the_platform(simulated, tmp_path):
    out, _ = simulated
    png = tmp_path / "animation.png"
    seconds = screenshot(out / "animation.html", png, tmp_path)
    image = matplotlib.image.imread(png)
    assert image.shape[:2] == (WINDOW[1], WINDOW[0])
    fractions = colour_fractions(png)
    assert platform_drawn(fractions), (
        f"the platform's colours are missing from the screenshot: {fractions} "
        f"(need {MIN_FRACTION}); screenshot {png}, {seconds:.1f} s")
    assert np.std(image[..., :3]) > 0.05  # not a uniform page


def test_the_check_rejects_a_page_without_the_platform(tmp_path):
    blank = tmp_path / "blank.html"
    blank.write_text("<!DOCTYPE html><html><body style='background:#ddd'>"
                     "<p>no platform here</p></body></html>")
    png = tmp_path / "blank.png"
    screenshot(blank, png, tmp_path)
    fractions = colour_fractions(png)
    assert not platform_drawn(fractions), fractions
