"""The dimensionless groups of a train (`DimensionlessGroups`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["DimensionlessGroups"]


@dataclass(frozen=True)
class DimensionlessGroups:
    """Part 2's dimensionless groups for chosen reference scales.

    Lengths are divided by the radius ``a``, time by ``1/Omega0`` with
    ``Omega0 = sqrt(k0/(m0 a))`` and velocities by ``V0 = a Omega0``; forces by
    ``k0 a`` and moments by ``k0 a**2``. Per-car and per-joint groups are
    arrays (one entry per car or joint).

    Attributes
    ----------
    k0 : float
        Reference stiffness, N/m.
    m0 : float
        Reference mass per unit length, kg/m.
    a : float
        Car radius, m (the reference length).
    time_scale : float
        Omega0 = sqrt(k0 / (m0 a)), 1/s.
    velocity_scale : float
        V0 = a Omega0, m/s.
    l : ndarray
        Half-length of each car over a, l* / a.
    mu : float
        Fluid mass per unit length over m0 (rho_f pi a^2 / m0).
    chi : float
        Confinement factor (R*^2 + a^2) / (R*^2 - a^2) (1 in open air).
    u : float
        Train speed U / V0.
    k_f, k_b : ndarray
        Front and back support springs of each car over k0.
    c_f, c_b : ndarray
        Front and back support dampers of each car over sqrt(k0 m0 a).
    k_eta, c_eta : ndarray
        Translational coupler spring over k0 and damper over sqrt(k0 m0 a),
        per joint.
    k_theta, c_theta : ndarray
        Rotational coupler spring over k0 a^2 and damper over
        a^2 sqrt(k0 m0 a), per joint.
    C_N, C_T : float
        Normal and tangential friction coefficients (already dimensionless).
    gamma : float
        The pressure-gradient group of Part 2 Eq. (1).
    c : float
        Still-air friction speed over V0 (`TrainParameters.still_air_velocity`).

    Examples
    --------
    >>> from trainss import preset
    >>> g = preset("sakuma2008-table1-air", U=172.2).dimensionless(k0=1e4)
    >>> round(g.u, 2), round(float(g.k_b[0]), 1), round(g.chi, 4)
    (50.0, 35.3, 1.4978)
    """

    k0: float
    m0: float
    a: float
    time_scale: float  # Omega0, 1/s
    velocity_scale: float  # V0, m/s
    l: np.ndarray
    mu: float
    chi: float
    u: float
    k_f: np.ndarray
    k_b: np.ndarray
    c_f: np.ndarray
    c_b: np.ndarray
    k_eta: np.ndarray
    c_eta: np.ndarray
    k_theta: np.ndarray
    c_theta: np.ndarray
    C_N: float
    C_T: float
    gamma: float
    c: float

    def omega(self, omega_si: Any) -> Any:
        """Dimensionless frequency of an angular frequency in rad/s.

        Parameters
        ----------
        omega_si : float or array_like
            Angular frequency, rad/s.

        Examples
        --------
        >>> from trainss import preset
        >>> g = preset("sakuma2008-table2").dimensionless()
        >>> round(float(g.omega(g.time_scale)), 12)
        1.0
        """
        return np.asarray(omega_si) / self.time_scale

    def speed(self, u: Any) -> Any:
        """Speed in m/s of a dimensionless speed ``u``.

        Parameters
        ----------
        u : float or array_like
            Dimensionless speed U / V0.

        Examples
        --------
        >>> from trainss import preset
        >>> round(float(preset("sakuma2008-table2").dimensionless().speed(5.0)), 1)
        102.3
        """
        return np.asarray(u) * self.velocity_scale
