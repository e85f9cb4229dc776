"""The reproduction's figures with fixed layouts (views.plots.fixed_layout), drawn from
hand-made results (no simulation): their size, that no text is clipped or overlaps the
text beside it, and the same files from a worker process as from this one."""

import numpy as np
import pytest
from PIL import Image

from stewart_fapc.config import loader
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.loop.results import Signal, SimulationResult
from stewart_fapc.studies import ablation, ensemble, reproduction
from stewart_fapc.views import plots



# Signal -> plotted value / SI value (views.plots: mm, N, kN; the pose's angles as its lengths).
PLOTTED = {"desired_pose": 1e3, "desired_stroke": 1e3, "tracking_error": 1e3, "rate_error": 1e3,
           "stroke_estimate_error": 1e3, "rate_estimate_error": 1e3,
           "perturbation_estimate": 1.0, "actual_perturbation": 1.0, "control_force": 1e-3}


def result(scenario_name, controller, compensator, size, seed):
    """A 10 s run at 100 Hz whose plotted signals reach -``size`` (tick labels of up to
    6 characters: -20000)."""
    rng = np.random.default_rng(seed)
    scenario = variant_scenario(loader.load_scenario(scenario_name), controller, compensator,
                                "default")
    t = np.arange(1001) * 0.01
    signals = {}
    for k, (name, unit) in enumerate(PLOTTED.items()):
        wave = np.sin(2 * np.pi * (0.3 + 0.1 * k) * t[:, None] + rng.uniform(0, 6, 6))
        signals[name] = Signal(t, size / unit * wave * rng.uniform(0.5, 1.0, 6))
    # Bars spanning five decades (log axes).
    metrics = {"preset": "default", "max_peak_error_mm": 0.2 * 10.0 ** seed,
               "mean_settled_rms_error_mm": 0.05 * 3.0 ** seed,
               "mean_chattering_N": 15000.0 / (seed + 1)}
    return SimulationResult(scenario=scenario, signals=signals, metrics=metrics)


@pytest.fixture(scope="module")
def grouped():
    return {(name, "default"): {variant: result(name, *variant, 2.0 * 10.0 ** (i % 5), i)
                                for i, variant in enumerate(ablation.VARIANTS)}
            for name in ("simulation", "experiment-like")}


def drawn_ticklabels(axis, limits):
    """The tick labels ``axis`` draws: visible, non-empty, at a tick inside ``limits``."""
    low, high = sorted(limits)
    return [tick.label1 for tick in axis.get_major_ticks() + axis.get_minor_ticks()
            if tick.label1.get_visible() and tick.label1.get_text()
            and low * (1 - 1e-9) <= tick.get_loc() <= high * (1 + 1e-9)]


def check_layout(figure):
    """Everything drawn is inside the canvas, and no text of an axes (title, axis labels,
    tick labels) overlaps another axes or another axes' texts."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    width, height = figure.get_size_inches()
    drawn = figure.get_tightbbox(renderer)  # inches
    assert drawn.x0 >= 0 and drawn.y0 >= 0 and drawn.x1 <= width and drawn.y1 <= height, \
        f"clipped: {drawn} drawn on a {width} x {height} in canvas"
    texts = {}
    for ax in figure.axes:
        found = [ax.title, ax.xaxis.label, ax.yaxis.label]
        found += drawn_ticklabels(ax.xaxis, ax.get_xlim())
        found += drawn_ticklabels(ax.yaxis, ax.get_ylim())
        texts[ax] = [(t.get_text(), t.get_window_extent(renderer)) for t in found
                     if t.get_visible() and t.get_text()]
        assert drawn_ticklabels(ax.yaxis, ax.get_ylim()), ax.get_title()
    for ax in figure.axes:
        for other in figure.axes:
            if other is ax:
                continue
            for text, box in texts[ax]:
                assert not box.overlaps(other.bbox), f"{text!r} over the axes {other.get_title()!r}"
                for text_2, box_2 in texts[other]:
                    assert not box.overlaps(box_2), f"{text!r} over {text_2!r}"


def test_fixed_layout_places_the_axes_at_the_margins_in_inches():
    figure, axes = plots.plt.subplots(2, 1, figsize=(8, 6))
    plots.fixed_layout(figure, left=1.0, right=0.5, top=0.25, bottom=0.75, hspace=0.5)
    top, bottom = (ax.get_position() for ax in axes)
    assert bottom.x0 * 8 == pytest.approx(1.0) and (1 - bottom.x1) * 8 == pytest.approx(0.5)
    assert bottom.y0 * 6 == pytest.approx(0.75) and (1 - top.y1) * 6 == pytest.approx(0.25)
    assert (top.y0 - bottom.y1) * 6 == pytest.approx(0.5)
    assert top.height == pytest.approx(bottom.height)
    plots.plt.close(figure)


def test_a_fixed_layout_figure_is_saved_whole_and_any_other_cropped(tmp_path):
    fixed = plots.fixed_layout(plots.plt.subplots(figsize=(8, 3.5))[0])
    loose = plots.plt.subplots(figsize=(8, 3.5))[0]
    with Image.open(plots.save_figure(fixed, tmp_path / "fixed.png")) as image:
        assert image.size == (880, 385)  # 8 x 3.5 in at 110 dpi
    with Image.open(plots.save_figure(loose, tmp_path / "loose.png")) as image:
        assert image.size[0] < 880 and image.size[1] < 385  # the tight bbox


@pytest.mark.parametrize("index", range(12 + 2))
def test_no_text_of_a_reproduction_figure_is_clipped_or_overlaps(grouped, index):
    series, bars = reproduction._figure_specs(grouped)
    name, function, arguments = (series + bars)[index]
    figure = getattr(plots, function)(*arguments)
    check_layout(figure)
    plots.plt.close(figure)


def test_the_workers_write_the_same_files_as_this_process(grouped, tmp_path):
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    serial.mkdir()
    parallel.mkdir()
    for folder, jobs in ((serial, 1), (parallel, 2)):  # the figures as the reproduction draws them
        paths = ensemble.run_tasks([], jobs=jobs, progress=False,
                                   extra=reproduction._figure_calls(grouped, folder))
        assert sorted(p.name for p in paths) == sorted(p.name for p in folder.iterdir())
    names = sorted(p.name for p in serial.iterdir())
    assert len(names) == 12 + 2 and "ablation_experiment-like_default.png" in names
    assert names == sorted(p.name for p in parallel.iterdir())
    for name in names:
        assert (serial / name).read_bytes() == (parallel / name).read_bytes(), name


def test_the_ablation_figure_of_runs_shorter_than_1_s_fits():
    # The settled figures are NaN or None: their titles get the long "n/a" note.
    rows = [dict(controller=c, compensator=k, preset="default", max_peak_error_mm=3.0,
                 mean_settled_rms_error_mm=None, mean_chattering_N=float("nan"))
            for c, k in ablation.VARIANTS]
    figure = plots.ablation_figure(rows)
    assert figure.axes[1].get_title().endswith("(n/a: run shorter than 1 s)")
    check_layout(figure)
    plots.plt.close(figure)
