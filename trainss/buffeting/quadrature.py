"""Fixed nodes and weights of the W_d-weighted mean squares under the frozen field (for design).

`comfort_quadrature` freezes `buffeting_response`'s frequency grid of one train
into nodes with non-negative weights; `ComfortQuadrature.a_wd_rms` evaluates
the weighted RMS of any train on them, which is what a damper design iterates
on (`trainss.design_dampers`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arguments import check_paper_car
from .._checks import increasing_grid, real_scalar
from .._integrals import weights as quadrature_weights
from ..comfort import wd_weighting
from ..errors import InputError, InputTypeError
from ..model import assemble
from ..parameters import TrainParameters
from ..solvers import solve_block_tridiagonal
from .field import BuffetingForce, floor_points
from .forces import car_phasors
from .grids import GRID_DENSITY_RANGE, frequency_grid, train_spectrum
from .spectra import dynamic_blocks, matrix_blocks

__all__ = ["ComfortQuadrature", "comfort_quadrature"]


@dataclass(frozen=True)
class ComfortQuadrature:
    """Fixed nodes and weights of the W_d-weighted mean squares.

    For the frozen field, the W_d-weighted mean square floor acceleration of
    car j at zeta is approximated by
    a_Wd^2 = sum_k w_k |y_hat_j(omega_k) + zeta alpha_hat_j(omega_k)|^2, with
    q_hat(omega_k) = Z(omega_k)^{-1} P_k the response to the unit travelling
    sinusoid at lambda = V_E / f_k (times the field's amplitude on each car),
    and w_k = c_k S(f_k) |W_d(f_k)|^2 omega_k^4 >= 0, c_k the weights of
    `buffeting_response`'s own integrals (`trainss._integrals`, all >= 0). Per train speed: ``omega`` (rad/s),
    ``phasors`` (n_k, 2N) and ``weights`` (n_k,); the nodes are the grid of
    `buffeting_response` for the train the quadrature was built for, so a
    design that moves the response peaks must check itself against
    `buffeting_response` (`trainss.design_dampers` does).

    Attributes
    ----------
    speeds_mps : ndarray
        Train speeds U, m/s.
    omega : tuple of ndarray
        Node frequencies omega_k at each speed, rad/s.
    phasors : tuple of ndarray
        Generalized-force phasors P_k (n_k, 2N) of the travelling sinusoid of
        unit force per length (1 N/m) at each node, per speed.
    weights : tuple of ndarray
        Non-negative weights w_k (n_k,) at each speed, (N/m)^2/s^4: times
        |y_hat + zeta alpha_hat|^2 per unit force per length they give
        (m/s^2)^2.
    positions : tuple of str
        Names of the floor points.
    position_zeta_m : ndarray
        Their positions zeta along each car from its centre, m,
        (n_positions, N).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, buffeting_response, comfort_quadrature, preset
    >>> p = preset("sakuma2008-table2")
    >>> quad = comfort_quadrature(p, BuffetingForce(), [80.0, 100.0])
    >>> exact = buffeting_response(p, BuffetingForce(), [80.0, 100.0]).a_wd_rms_mps2
    >>> bool(np.abs(quad.a_wd_rms(p) / exact - 1).max() < 2e-3)
    True
    """

    speeds_mps: np.ndarray
    omega: tuple
    phasors: tuple
    weights: tuple
    positions: tuple[str, ...]
    position_zeta_m: np.ndarray

    def a_wd_rms(self, params: TrainParameters, without: Iterable[str] | str = ()) -> np.ndarray:
        """W_d-weighted RMS on these nodes, m/s^2 (speed, car, position).

        Parameters
        ----------
        params : TrainParameters
            The train (dampers may differ from the one the nodes came from);
            its U is replaced by each speed.
        without : iterable of str
            Term groups switched off.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> from trainss import BuffetingForce, comfort_quadrature, preset
        >>> p = preset("sakuma2008-table2")
        >>> quad = comfort_quadrature(p, BuffetingForce(), [100.0])
        >>> bool((quad.a_wd_rms(p.replace(c_f=1.5e5, c_b=1.5e5)) < quad.a_wd_rms(p)).all())
        True
        """
        out = []
        for U, omega, phasors, weights in zip(self.speeds_mps, self.omega, self.phasors, self.weights):
            mats = assemble(params.replace(U=float(U)), without=without, sparse=True)
            q = solve_block_tridiagonal(*dynamic_blocks(matrix_blocks(mats), omega),
                                        phasors.reshape(omega.size, -1, 2))
            floor = q[:, :, None, 0] + self.position_zeta_m.T[None] * q[:, :, None, 1]
            out.append(np.sqrt(np.tensordot(weights, np.abs(floor) ** 2, axes=(0, 0))))
        return np.array(out)


def comfort_quadrature(params: TrainParameters, force: BuffetingForce, speeds: Any, *,
                       positions: Mapping[str, Any] | None = None, grid_density: float = 0.5,
                       without: Iterable[str] | str = ()) -> ComfortQuadrature:
    """Nodes and weights for the W_d-weighted mean squares of a train.

    The nodes are `buffeting_response`'s frequency grid of ``params`` at each
    train speed (at ``grid_density``), the weights those of its integrals
    (`trainss._integrals`: Simpson's rule on near-even pairs of steps,
    trapezoids elsewhere, all >= 0) times S(f) |W_d(f)|^2 omega^4, for the
    frozen field.

    Parameters
    ----------
    params : TrainParameters
        The train whose modes place the nodes.
    force : BuffetingForce
        The field (frozen coherence).
    speeds : array_like
        Train speeds U, m/s (> 0).
    positions : mapping, optional
        Floor points as in `buffeting_response`.
    grid_density : float
        Density of the grid (0.01 to 100; 1 is `buffeting_response`'s default).
    without : iterable of str
        Term groups switched off.

    Returns
    -------
    ComfortQuadrature

    Examples
    --------
    >>> from trainss import BuffetingForce, comfort_quadrature, preset
    >>> quad = comfort_quadrature(preset("sakuma2008-table2"), BuffetingForce(), [100.0])
    >>> quad.phasors[0].shape[1], bool((quad.weights[0] >= 0).all())
    (10, True)
    """
    check_paper_car(params, "comfort_quadrature",
                    "its block solves hold the paper car's 2 x 2 blocks; use lti_response on a trainss.plant")
    if not isinstance(force, BuffetingForce):
        raise InputTypeError(f"force = {force!r} is not a BuffetingForce")
    if force.coherence != "frozen":
        raise InputError(f"coherence = {force.coherence!r}: the comfort quadrature is for the frozen field")
    if force.has_wake:
        raise InputError(f"wake_C_W = {force.wake_C_W!r}: the comfort quadrature is for the field alone (one "
                         "phasor per node); design with wake_C_W = 0, and check the design with buffeting_response")
    speeds = increasing_grid("speeds", speeds, low=0.0, low_open=True, unit="m/s")
    density = real_scalar("grid_density", grid_density, low=GRID_DENSITY_RANGE[0], high=GRID_DENSITY_RANGE[1])
    names, zeta = floor_points(params, positions)
    wd = wd_weighting()
    omegas, phasors, weights = [], [], []
    for U in speeds:
        p = params.replace(U=float(U))
        spectrum = train_spectrum(p, assemble(p, without=without, sparse=True), without)
        if not spectrum.stable:
            raise InputError(f"at U = {U:g} m/s {spectrum.no_response()} to weight")
        f = frequency_grid(p, force, density, spectrum)
        omega = 2 * np.pi * f
        omegas.append(omega)
        phasors.append(car_phasors(p, force, f).reshape(f.size, -1))
        weights.append(quadrature_weights(f, force.knots_hz(p)) * force.psd(p, f) * np.abs(wd(1j * omega)) ** 2
                       * omega**4)
    return ComfortQuadrature(speeds_mps=speeds, omega=tuple(omegas), phasors=tuple(phasors),
                             weights=tuple(weights), positions=names, position_zeta_m=zeta)
