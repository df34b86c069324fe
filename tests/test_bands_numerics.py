"""Numerics of the pass bands: bounded work on any legal train, no NaN velocities.

`bands` refines band edges and extreme velocities by root searches started at every sign change of
c_gp and c_ph - c_gp on its grid. On a branch that does not propagate (Re omega = 0 to round-off)
those signs are noise and changed at every other grid point: some 900 searches of 20 solves each,
20-60 s. The work is bounded here by counting solves, not by timing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

import trainss.waves.dispersion_relation as dispersion_relation  # where bands solves its cells
from trainss import TrainParameters, bands, dispersion, preset

# the slowest of 120 random trains (56 s): Mode 1 overdamped by c_b, Re omega ~ 1e-17 along the zone
OVERDAMPED = dict(car_length=11.9716, radius=2.9311, rho_car=356.35, beta=0.27875, k_f=154446.8, k_b=9834.51,
                  c_f=0.0, c_b=572661.8, k_eta=88972.4, c_eta=1606.5, k_theta=69622.6, c_theta=0.0, rho_f=0.0,
                  tunnel_radius_ratio=3.7424, C_N=1.031e-4, C_T=4.918e-3, C_D=0.6185, C_b=2.155e-3, f_n=0.39682,
                  f_t=0.50002, gamma=-0.50145, U=0.0)
MAX_SOLVES = 1500  # calls of the unit-cell solver per `bands` (the grid is one call); 450-580 measured at most


def _log_uniform(low: float, high: float):
    return st.floats(math.log10(low), math.log10(high)).map(lambda e: 10.0 ** e)


def _or_zero(strategy):
    return st.one_of(st.just(0.0), strategy)


legal_trains = st.builds(
    TrainParameters, n_cars=st.just(5), car_length=_log_uniform(5, 50), radius=_log_uniform(0.5, 3),
    rho_car=_log_uniform(50, 1000), beta=st.floats(0, 1), k_f=_or_zero(_log_uniform(1e3, 1e7)),
    k_b=_or_zero(_log_uniform(1e3, 1e7)), c_f=_or_zero(_log_uniform(1e2, 1e6)), c_b=_or_zero(_log_uniform(1e2, 1e6)),
    k_eta=_or_zero(_log_uniform(1e2, 1e7)), c_eta=_or_zero(_log_uniform(1e2, 1e5)),
    k_theta=_or_zero(_log_uniform(1e4, 1e9)), c_theta=_or_zero(_log_uniform(1e2, 1e6)),
    rho_f=_or_zero(_log_uniform(0.1, 2)), tunnel_radius_ratio=st.one_of(st.just(math.inf), _log_uniform(1.05, 5)),
    C_N=_or_zero(_log_uniform(1e-4, 0.05)), C_T=_or_zero(_log_uniform(1e-4, 0.05)),
    C_D=_or_zero(_log_uniform(1e-3, 1)), C_b=_or_zero(_log_uniform(1e-3, 1)), f_n=st.floats(0, 1),
    f_t=st.floats(0, 1), gamma=st.floats(-1, 1), U=_or_zero(_log_uniform(1, 500)))


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(train=legal_trains)
@example(train=TrainParameters(**OVERDAMPED))
@example(train=preset("sakuma2008-table1-vacuum", k_f=0.0, k_b=0.0, k_eta=0.0))
def test_bands_of_any_legal_train_take_bounded_work_and_no_nan(train, monkeypatch):
    solves = []
    solver = dispersion_relation.cells_at

    def counted(blocks, k, **options):
        solves.append(len(k))
        return solver(blocks, k, **options)

    monkeypatch.setattr(dispersion_relation, "cells_at", counted)
    result = bands(train)
    assert len(solves) <= MAX_SOLVES
    for band in result.bands:
        values = [v for v in band.to_dict().values() if isinstance(v, float)]
        assert all(math.isfinite(v) for v in values), band


def test_free_train_waves_stand_still():
    # no spring holds the cars (k_f = k_b = k_eta = k_theta = 0) and no flow: omega = 0 at every k, a
    # quadruple root where the eigenvector formula is 0/0; the branches are constant, so c_gp = 0 exactly
    free = preset("sakuma2008-table1-vacuum", k_f=0.0, k_b=0.0, k_eta=0.0)
    k = np.linspace(-math.pi, math.pi, 9)
    for d in (dispersion(free, k), dispersion(free, [0.5])):
        assert np.all(d.omega == 0) and np.all(d.group_velocity == 0)
    assert all(b.f_max_hz == 0 and b.cgp_max_mps == 0 for b in bands(free).bands)


def test_where_two_branches_meet_the_group_velocity_is_their_central_slope():
    # k_theta alone holds the yaw: Mode 2 is omega = w_max sin(|k|/2) (a double root at k = 0, a kink
    # there); Mode 1, free, stays at omega = 0
    yaw_only = preset("sakuma2008-table1-vacuum", k_f=0.0, k_b=0.0, k_eta=0.0, k_theta=3.0e7)
    k = np.linspace(-math.pi, math.pi, 401)
    d = dispersion(yaw_only, k)
    assert np.all(np.isfinite(d.group_velocity))
    w_max = d.omega[-1, 2].real
    # Mode 1's double root at 0 is solved to sqrt(eps) of the scale, and so is its slope
    np.testing.assert_allclose(d.group_velocity[:, :2], 0.0, atol=1e-7 * 25 * w_max)
    np.testing.assert_allclose(d.omega[:, 2].real, w_max * np.abs(np.sin(k / 2)), rtol=1e-9, atol=1e-9 * w_max)
    slope = 25.0 * w_max * 0.5 * np.cos(k / 2) * np.sign(k)  # l_car d omega/dk, m/s, away from k = 0
    away = np.abs(k) > 0.05
    np.testing.assert_allclose(d.group_velocity[away, 2], slope[away], rtol=1e-7, atol=1e-9 * 25 * w_max)
    assert d.group_velocity[200, 2] == pytest.approx(0.0, abs=1e-9)  # the kink: mean of the two slopes
