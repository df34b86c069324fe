"""Shared test set-up: every figure a test draws is closed after it (no build-up of open figures)."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


# Doctests cannot carry a marker: the slow ones by name. A name that no longer matches a doctest of its
# module is an error, so that a moved function does not slip back into the quick loop unnoticed.
SLOW_DOCTESTS = {
    "trainss.stability.first_onset",                  # a 300-car train's banded first onset
    "trainss.active.design.ActiveDesign",             # each designs a scheduled active suspension
    "trainss.active.design.ActiveDesign.closed_loop",
    "trainss.active.design.ActiveDesign.controller",
    "trainss.active.design.ActiveDesign.loop_response",
    "trainss.active.design.ActiveDesign.plot",
    "trainss.active.design.ActiveDesign.plot_robustness",
    "trainss.active.design.ActiveDesign.to_dict",
    "trainss.plots.active.plot_active_robustness",
    "trainss.active.design.design_active",
    "trainss.active.schedule.Schedule.discrete_plant",
    "trainss.active.simulation.simulate_schedule",
    "trainss.plots.active.plot_active_design",
    "trainss.ride.analysis.ride_response",            # a bogie train under buffeting and the track
    "trainss.ride.results.RideResponse",
    "trainss.plots.random_responses.plot_ride_response",
}


def pytest_collection_modifyitems(config, items):
    doctests = {item.name: item for item in items if isinstance(item, pytest.DoctestItem)}
    modules = {name.rpartition(".")[0] for name in doctests}
    for name in sorted(SLOW_DOCTESTS):
        if name in doctests:
            doctests[name].add_marker(pytest.mark.slow)
        elif any(name.startswith(module + ".") for module in modules):
            raise pytest.UsageError(f"conftest.py: SLOW_DOCTESTS names {name}, which is not a doctest")

