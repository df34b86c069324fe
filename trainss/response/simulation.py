"""The response from rest, in time (`simulate`), at Part 2's time step (`paper_time_step`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import control
import numpy as np

from .._arguments import check_instance, check_params
from .._checks import one_of, real_scalar, time_grid
from ..forcing import TravellingForce, entry_times, force_signals, generalized_forces
from ..model import assemble
from ..parameters import TrainParameters
from ..solvers import SINUSOIDAL_METHODS, integrate, integrate_sinusoidal
from ..statespace import input_names, plant, state_names
from .steady import check_window

__all__ = ["simulate", "paper_time_step", "SIMULATION_METHODS"]


SIMULATION_METHODS = SINUSOIDAL_METHODS
"""The integrators of `simulate`: ``"exact"`` and ``"rk4"`` (`trainss.solvers.integrate_sinusoidal`)."""

BANDED_SIMULATION_CARS = 100
"""Above this many cars ``"exact"`` with ``entry="all"`` steps the banded Newmark rule
(`trainss.solvers.integrate`) at Part 2's step (or ``dt``) instead of a dense (4N + 2)-state
matrix exponential: O(N) per step, within 3e-5 of the peak (120 cars, measured). With
``entry="tunnel"`` each car's switch-on is a jump, which would cost the rule an O(dt) error
(2e-3 measured), so those runs stay exact."""

PAPER_DIMENSIONLESS_STEP = 0.01
"""Part 2's RK4 step in dimensionless time tau = Omega0 t."""


def paper_time_step(params: TrainParameters, k0: float | None = None) -> float:
    """Part 2's RK4 step, 0.01 in tau = Omega0 t, in seconds.

    ``k0`` (N/m) sets Omega0 = sqrt(k0 / (m0 a)); default k0 = k_b.

    Parameters
    ----------
    params : TrainParameters
        The train (its radius and mass per length set Omega0).
    k0 : float, optional
        Reference stiffness, N/m (default ``k_b``).

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.response import paper_time_step
    >>> round(paper_time_step(preset("sakuma2008-table2")) * 1e3, 4)  # ms
    0.865
    """
    check_params(params)
    return PAPER_DIMENSIONLESS_STEP / params.dimensionless(k0=k0).time_scale


def _banded_states(params: TrainParameters, force: TravellingForce, timepts: np.ndarray,
                   step: float, without: Iterable[str] | str) -> np.ndarray:
    """States (q, q') (4N, n_t) of a long train from rest by `trainss.solvers.integrate`.

    The force is on every car from t = 0; equal steps <= ``step`` land on
    every output time.
    """
    mats = assemble(params, without=without, sparse=True)
    phasors = generalized_forces(params, force)

    def forces(t: float) -> np.ndarray:
        return (phasors * np.exp(1j * force.omega * t)).real

    n = mats.M.shape[0]
    q, qdot = np.zeros(n), np.zeros(n)
    if timepts[0] > 0:
        lead_in = np.linspace(0.0, timepts[0], math.ceil(timepts[0] / step) + 1)
        to_start = integrate(mats, forces, lead_in, every=lead_in.size - 1)
        q, qdot = to_start.q[-1], to_start.qdot[-1]
    per_output = math.ceil((timepts[1] - timepts[0]) / step)
    fine = np.linspace(timepts[0], timepts[-1], (timepts.size - 1) * per_output + 1)
    traj = integrate(mats, forces, fine, q0=q, qdot0=qdot, every=per_output)
    return np.hstack([traj.q, traj.qdot]).T


def simulate(params: TrainParameters, force: TravellingForce, timepts: Any, method: str = "exact",
             entry: str = "all", dt: float | None = None, *, k0: float | None = None,
             without: Iterable[str] | str = ()) -> control.TimeResponseData:
    """Time response from rest at t = 0 to a travelling force.

    Parameters
    ----------
    params : TrainParameters
        The train.
    force : TravellingForce
        The force (resolved against ``params``).
    timepts : array_like
        Output times in s, increasing, >= 0 (equally spaced for ``"exact"``).
    method : {"exact", "rk4"}
        ``"exact"``: the plant plus a sinusoid generator, integrated by its
        matrix exponential with `control.forced_response` (no interpolation
        of the input); with ``entry="all"`` and more than
        `BANDED_SIMULATION_CARS` cars, the banded Newmark rule of
        `trainss.solvers.integrate` instead (same result to about 1e-5, O(N)
        per step). ``"rk4"``: Part 2's fixed-step
        fourth-order Runge-Kutta on Eq. (24); steps land on every output time.
    entry : {"all", "tunnel"}
        ``"all"``: force on every car from t = 0 (as in Part 2). ``"tunnel"``:
        on car j from t_j = L_j / U, once the head is L_j into the tunnel.
    dt : float, optional
        Largest RK4 (or banded Newmark) step in s. Default: the paper's 0.01
        in tau = Omega0 t, with Omega0 = sqrt(k0 / (m0 a)) and k0 = k_b
        unless ``k0`` is given.
    k0 : float, optional
        Reference stiffness (N/m) for the default step.
    without : iterable of str
        Term groups switched off in the matrices (see `trainss.model`).

    Returns
    -------
    control.TimeResponseData
        Outputs ``y[j]`` (m), ``alpha[j]`` (rad) (a bogie train's outputs are
        all its coordinates: also ``phi[j]``, ``y_b[i]``, ``psi_b[i]``); states
        as `trainss.plant`; inputs ``Fy[j]`` (N), ``Mz[j]`` (N m).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import TravellingForce, preset, simulate
    >>> p = preset("sakuma2008-table2", n_cars=2)
    >>> t = np.linspace(0, 1, 101)
    >>> exact = simulate(p, TravellingForce(wavelength=30.0), t)
    >>> rk4 = simulate(p, TravellingForce(wavelength=30.0), t, method="rk4")
    >>> exact.outputs.shape
    (4, 101)
    >>> bool(np.allclose(exact.outputs, rk4.outputs, rtol=0, atol=1e-9 * abs(exact.outputs).max()))
    True
    """
    check_params(params)
    check_instance("force", force, TravellingForce, "give a trainss.TravellingForce(wavelength=...)")
    one_of("method", method, SIMULATION_METHODS)
    timepts = time_grid("timepts", timepts, equally_spaced=method == "exact")
    if dt is not None:
        dt = real_scalar("dt", dt, low=0.0, low_open=True, unit="s")
    elif method == "rk4":
        dt = paper_time_step(params, k0)
    force = force.resolve(params)
    stepped = method == "rk4" or (entry == "all" and params.n_cars > BANDED_SIMULATION_CARS)
    check_window(force.omega, timepts, (dt or paper_time_step(params, k0)) if stepped else None)
    starts = np.repeat(entry_times(params, entry), 2)
    if method == "exact" and entry == "all" and params.n_cars > BANDED_SIMULATION_CARS:
        states = _banded_states(params, force, timepts, dt or paper_time_step(params, k0), without)
    else:
        sys = plant(params, without=without)
        states = integrate_sinusoidal(sys.A, sys.B, generalized_forces(params, force), [force.omega], timepts,
                                      starts=starts, method=method, dt=dt)[0]
    names = state_names(params)
    ndof = len(names) // 2
    return control.TimeResponseData(
        timepts, states[:ndof], states=states, inputs=force_signals(params, force, timepts, entry),
        output_labels=names[:ndof], state_labels=names, input_labels=input_names(params.n_cars),
        title=f"travelling force, lambda_E = {force.wavelength:g} m, V_E = {force.speed:g} m/s "
              f"({method}, entry={entry})", sysname="train")
