"""Conventions every public name keeps (python-control's), checked over the whole package.

- The plotting contract (docs/architecture.md, `trainss.plots`): every plot
  function and every result's drawing method takes ``ax=`` (one Axes per
  panel), draws there and nowhere else, and returns a `control.ControlPlot`
  of those Axes.
- Unknown keywords: every public callable taking ``**kwargs`` raises
  ``TypeError`` naming a keyword it does not know.

Each check finds its callables by walking the package, and a completeness test
fails when a new plot or ``**kwargs`` callable has no small case here.
"""

from __future__ import annotations

import functools
import inspect
import re

import matplotlib

matplotlib.use("Agg")

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from test_docstrings import PUBLIC

import trainss
from trainss import plots

FORCE_50 = trainss.TravellingForce(wavelength=50.0)
FORCE_30 = trainss.TravellingForce(wavelength=30.0)


@functools.cache
def result(kind: str):
    """Small results of each kind, built once."""
    air1 = trainss.preset("sakuma2008-table1-air", n_cars=1)
    table2 = trainss.preset("sakuma2008-table2", n_cars=2)
    table3 = trainss.preset("sakuma2008-table3")
    build = {
        "dispersion": lambda: trainss.dispersion(trainss.preset("sakuma2008-table1-vacuum"), [0.5, 1.0]),
        "wave_loci": lambda: trainss.wave_loci(trainss.preset("sakuma2008-table1-air"), 1.0, [0.0, 10.0]),
        "transmission": lambda: trainss.transmission(trainss.preset("sakuma2008-table1-vacuum", n_cars=3),
                                                     [4.0, 5.0]),
        "design": lambda: trainss.design_dampers(table2, FORCE_50, ["c_f"], speeds=[34.0, 36.0], starts=1,
                                                 verify=False),
        "front": lambda: trainss.pareto_front(table2, [1e5, 3e5], FORCE_50, ["c_f"], speeds=[34.0, 36.0],
                                              starts=1),
        "damper_locus": lambda: trainss.damper_locus(table2, "c_f", np.linspace(0.0, 2e5, 5)),
        "eigen_loci": lambda: trainss.eigen_loci(air1, [0.0, 50.0, 100.0]),
        "map": lambda: trainss.stability_map(air1, {"U": [0.0, 200.0, 400.0], "beta": [0.5, 0.72]},
                                             scheduler="serial", progress=False),
        "force_amplitudes": lambda: trainss.force_amplitudes(trainss.preset("sakuma2008-table2"),
                                                             [10.0, 20.0, 30.0]),
        "steady_state": lambda: trainss.steady_state(trainss.preset("sakuma2008-table2"), FORCE_30),
        "resonance_speeds": lambda: trainss.resonance_speeds(table3, [30.0, 50.0, 100.0]),
        "resonance_sweep": lambda: trainss.resonance_sweep(table3, FORCE_50, np.arange(30.0, 40.0)),
        "simulation": lambda: trainss.simulate(table2, FORCE_30, np.linspace(0.0, 1.0, 11)),
        "speed_model": lambda: trainss.speed_model(air1),
        "buffeting": lambda: trainss.buffeting_response(table2, trainss.BuffetingForce(), [80.0, 100.0]),
        "ride": lambda: trainss.ride_response(trainss.preset("hs-bogie", n_cars=2),
                                              [trainss.BuffetingForce(), trainss.TrackIrregularity()], [60.0, 80.0]),
        "active": lambda: trainss.design_active(trainss.preset("sakuma2008-table2", n_cars=1), speeds=[50.0, 100.0],
                                                critical_scan_max=200.0),
    }
    return build[kind]()


def _mark_clearance(ax):
    np.ravel(np.asarray(ax, dtype=object))[0].plot([0.0, 1.0], [0.0, 3.0])  # it marks axes already drawn
    return plots.mark_clearance(ax, 2.0)


# name -> (draw(ax) -> ControlPlot, number of panels)
PLOTS = {
    "trainss.plots.plot_dispersion": (lambda ax: plots.plot_dispersion(result("dispersion"), ax=ax), 3),
    "trainss.waves.dispersion_relation.Dispersion.plot": (lambda ax: result("dispersion").plot(ax=ax), 3),
    "trainss.plots.plot_wave_loci": (lambda ax: plots.plot_wave_loci(result("wave_loci"), ax=ax), 2),
    "trainss.waves.speed_loci.WaveLoci.plot": (lambda ax: result("wave_loci").plot(ax=ax), 2),
    "trainss.plots.plot_transmission": (lambda ax: plots.plot_transmission(result("transmission"), ax=ax), 2),
    "trainss.response.train_transmission.Transmission.plot": (lambda ax: result("transmission").plot(ax=ax), 2),
    "trainss.plots.plot_damper_design": (lambda ax: plots.plot_damper_design(result("design"), ax=ax), 1),
    "trainss.design.results.DamperDesign.plot": (lambda ax: result("design").plot(ax=ax), 1),
    "trainss.plots.plot_pareto_front": (lambda ax: plots.plot_pareto_front(result("front"), ax=ax), 1),
    "trainss.design.tradeoffs.ParetoFront.plot": (lambda ax: result("front").plot(ax=ax), 1),
    "trainss.plots.plot_damper_locus": (lambda ax: plots.plot_damper_locus(result("damper_locus"), ax=ax), 1),
    "trainss.plots.plot_damper_bode": (
        lambda ax: plots.plot_damper_bode(*(2 * [trainss.plant(trainss.preset("sakuma2008-table2", n_cars=2))[
            "y[2]", "Fy[2]"]]), ax=ax),
        2),
    "trainss.plots.plot_eigen_loci": (lambda ax: plots.plot_eigen_loci(result("eigen_loci"), ax=ax), 2),
    "trainss.stability.EigenLoci.plot": (lambda ax: result("eigen_loci").plot(ax=ax), 2),
    "trainss.plots.plot_root_locus": (lambda ax: plots.plot_root_locus(result("eigen_loci"), ax=ax), 1),
    "trainss.stability.EigenLoci.root_locus": (lambda ax: result("eigen_loci").root_locus(ax=ax), 1),
    "trainss.plots.plot_stability_map": (lambda ax: plots.plot_stability_map(result("map"), ax=ax), 1),
    "trainss.plots.plot_force_amplitudes": (
        lambda ax: plots.plot_force_amplitudes(result("force_amplitudes"), ax=ax), 1),
    "trainss.forcing.ForceAmplitudes.plot": (lambda ax: result("force_amplitudes").plot(ax=ax), 1),
    "trainss.plots.plot_mode_shapes": (
        lambda ax: plots.plot_mode_shapes(result("steady_state").snapshots([0.0, 0.25, 0.5]), ax=ax), 3),
    "trainss.response.steady.ModeShapes.plot": (
        lambda ax: result("steady_state").snapshots([0.0, 0.25, 0.5]).plot(ax=ax), 3),
    "trainss.plots.plot_steady_state": (lambda ax: plots.plot_steady_state(result("steady_state"), ax=ax), 2),
    "trainss.response.steady.SteadyState.plot": (lambda ax: result("steady_state").plot(ax=ax), 2),
    "trainss.plots.plot_resonance_speeds": (
        lambda ax: plots.plot_resonance_speeds(result("resonance_speeds"), ax=ax), 1),
    "trainss.response.resonance.ResonanceSpeeds.plot": (lambda ax: result("resonance_speeds").plot(ax=ax), 1),
    "trainss.plots.mark_clearance": (_mark_clearance, 1),
    "trainss.plots.plot_resonance_sweep": (
        lambda ax: plots.plot_resonance_sweep(result("resonance_sweep"), ax=ax), 1),
    "trainss.response.resonance.ResonanceSweep.plot": (lambda ax: result("resonance_sweep").plot(ax=ax), 1),
    "trainss.plots.plot_travelling_response": (
        lambda ax: plots.plot_travelling_response(result("simulation"), ax=ax), 2),
    "trainss.plots.plot_buffeting_response": (
        lambda ax: plots.plot_buffeting_response(result("buffeting"), "psd", ax=ax), 1),
    "trainss.buffeting.spectra.BuffetingResponse.plot": (lambda ax: result("buffeting").plot("speeds", ax=ax), 1),
    "trainss.plots.plot_ride_response": (lambda ax: plots.plot_ride_response(result("ride"), "psd", ax=ax), 1),
    "trainss.ride.results.RideResponse.plot": (lambda ax: result("ride").plot("speeds", quantity="wz", ax=ax), 1),
    "trainss.plots.plot_active_design": (lambda ax: plots.plot_active_design(result("active"), ax=ax), 2),
    "trainss.active.design.ActiveDesign.plot": (lambda ax: result("active").plot(ax=ax), 2),
    "trainss.plots.plot_active_robustness": (lambda ax: plots.plot_active_robustness(result("active"), ax=ax), 3),
    "trainss.active.design.ActiveDesign.plot_robustness": (lambda ax: result("active").plot_robustness(ax=ax), 3),
}


def drawing_callables() -> set[str]:
    """The public plot functions, and the public methods that draw (named plot*, or calling a plot function)."""
    found = {f"trainss.plots.{name}" for name in plots.__all__}
    calls = re.compile(r"\b(" + "|".join(plots.__all__) + r")\(")
    for name, obj in PUBLIC.items():
        method = name.rsplit(".", 1)[-1]
        if inspect.isfunction(obj) and "." in obj.__qualname__ and (
                method.startswith("plot") or calls.search(inspect.getsource(obj))):
            found.add(name)
    return found


def test_every_plot_is_checked():
    assert set(PLOTS) == drawing_callables()


def _supplied_axes(panels: int):
    fig = Figure(layout="constrained")
    return fig, fig.subplots(panels, 1, squeeze=False)[:, 0]


@pytest.mark.parametrize("name", sorted(PLOTS))
def test_plot_draws_on_the_given_axes_and_returns_a_control_plot(name):
    draw, panels = PLOTS[name]
    fig, axes = _supplied_axes(panels)
    open_figures = plt.get_fignums()
    cplt = draw(axes[0] if panels == 1 else axes)
    assert isinstance(cplt, control.ControlPlot), f"{name} returned {type(cplt).__name__}"
    assert cplt.figure is fig
    assert cplt.axes.shape == (panels, 1)
    assert all(got is given for got, given in zip(cplt.axes[:, 0], axes))
    assert plt.get_fignums() == open_figures, f"{name} opened a figure of its own"
    for ax in axes:
        assert ax.has_data(), f"{name} left a panel empty"
    drawn = [line for lines in cplt.lines.flat for line in lines]
    assert drawn and all(isinstance(line, Line2D) and line.axes in axes for line in drawn)
    if isinstance(cplt.legend, np.ndarray):
        assert cplt.legend.shape == cplt.axes.shape


@pytest.mark.parametrize("name", sorted(PLOTS))
def test_plot_refuses_the_wrong_number_of_axes(name):
    draw, panels = PLOTS[name]
    _, axes = _supplied_axes(panels + 1)
    with pytest.raises(ValueError, match=f"ax has {panels + 1} Axes; this plot draws {panels} panel"):
        draw(axes)


def test_plot_refuses_what_is_not_axes():
    with pytest.raises(TypeError, match="not a matplotlib Axes"):
        plots.plot_resonance_speeds(result("resonance_speeds"), ax="top")


# ---- unknown keywords --------------------------------------------------------------------------
# name -> call(**extra) with valid arguments otherwise
TAKES_KWARGS = {
    "trainss.buffeting.field.BuffetingForce.from_car_forces": lambda **extra: trainss.BuffetingForce.from_car_forces(
        trainss.preset("sakuma2008-table2", n_cars=2), [1.0, 2.0], [[1.0, 1.0], [1.0, 1.0]], **extra),
    "trainss.design.tradeoffs.pareto_front": lambda **extra: trainss.pareto_front(
        trainss.preset("sakuma2008-table2", n_cars=2), [1e5], FORCE_50, ["c_f"], **extra),
    "trainss.statespace.plants": lambda **extra: trainss.plants(result("speed_model"), [10.0, 20.0], **extra),
    "trainss.parameters.train.TrainParameters.replace": lambda **extra: trainss.TrainParameters().replace(**extra),
    "trainss.parameter_sets.preset": lambda **extra: trainss.preset("sakuma2008-table2", **extra),
    "trainss.plots.dampers.plot_damper_locus": lambda **extra: plots.plot_damper_locus(result("damper_locus"), **extra),
    "trainss.response.train_transmission.Transmission.plot": lambda **extra: result("transmission").plot(**extra),
    "trainss.stability.EigenLoci.plot": lambda **extra: result("eigen_loci").plot(**extra),
    "trainss.stability.EigenLoci.root_locus": lambda **extra: result("eigen_loci").root_locus(**extra),
    "trainss.waves.dispersion_relation.Dispersion.plot": lambda **extra: result("dispersion").plot(**extra),
    "trainss.waves.speed_loci.WaveLoci.plot": lambda **extra: result("wave_loci").plot(**extra),
}


def kwargs_callables() -> set[str]:
    """Public callables with a ``**kwargs`` parameter."""
    return {name for name, obj in PUBLIC.items()
            if any(p.kind is p.VAR_KEYWORD for p in _signature(obj).parameters.values())}


def _signature(obj) -> inspect.Signature:
    try:
        return inspect.signature(obj)
    except ValueError:  # an exception class without an __init__ of its own takes anything (BaseException's)
        return inspect.Signature()


def test_every_kwargs_callable_is_checked():
    assert set(TAKES_KWARGS) == kwargs_callables()


@pytest.mark.parametrize("name", sorted(TAKES_KWARGS))
def test_unknown_keyword_is_a_type_error_naming_it(name):
    with pytest.raises(TypeError, match="no_such_option"):
        TAKES_KWARGS[name](no_such_option=1)
    plt.close("all")


def test_ax_is_the_one_spelling_of_the_axes():
    # no second keyword (trainss 0.1.0's fig= and axes= were never released)
    for name in sorted(drawing_callables()):
        obj = PUBLIC.get(name) or getattr(plots, name.rsplit(".", 1)[-1])
        assert not {"fig", "axes"} & set(_signature(obj).parameters), name
    with pytest.raises(TypeError, match="fig"):
        result("dispersion").plot(fig=Figure())  # forwarded by **kwargs to plot_dispersion, which refuses it
