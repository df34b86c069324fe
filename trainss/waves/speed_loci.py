"""The loci of the waves at one k versus the speed, and where they lose stability (`wave_loci`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._arguments import check_params
from .._branches import Roots, follow, reorder, solve_cells
from .._checks import speed_scan
from ..errors import InputError
from ..model import BlochBlocks, bloch_blocks
from ..parameters import TrainParameters
from ..plots import plot_wave_loci
from .dispersion_relation import BRANCH_KINDS, BRANCH_MODES, branch_labels, check_k, uniform_car_length

__all__ = ["WaveOnset", "WaveLoci", "wave_loci"]


# an onset's critical root counts as non-oscillatory (divergence) below this fraction of the
# largest |Re omega| at the onset
DIVERGENCE_FREQUENCY_FRACTION = 0.05
# growth rates below this fraction of |omega| are round-off of a marginally stable (undamped) root
GROWTH_ROUND_OFF = 1e-12


# ---- loci versus speed ----------------------------------------------------------------------
@dataclass(frozen=True)
class WaveOnset:
    """A loss of stability of the waves at one k as the speed rises.

    The onset of the *infinite* train at the wavenumber k of its
    `WaveLoci`, a distinct concept from the finite train's `trainss.Onset`
    (a mode of N cars, with its shape and energy budget): the fields they
    share (``type``, ``U_mps``, ``f_hz``) mean the same, ``u`` adds the
    dimensionless speed and the sign of ``f_hz`` the direction of travel.

    Attributes
    ----------
    type : str
        ``"divergence"`` (the critical root is non-oscillatory: a branch's
        Re(omega) has reached zero, the backward wave is lost) or ``"flutter"``
        (an oscillatory root becomes unstable, e.g. after two branches coalesce).
    U_mps : float
        Speed at the onset, m/s (bisection to 1e-9 relative).
    u : float
        The same speed made dimensionless with k0 of `wave_loci`.
    f_hz : float
        Re(omega)/2pi of the critical root at the onset, Hz (its sign tells
        the direction of travel with that of k; of an equal pair, the
        positive one).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset, wave_loci
    >>> onset = wave_loci(preset("sakuma2008-table1-air"), np.pi, np.arange(0, 500, 50.0), k0=1e4).onsets[0]
    >>> onset.type, round(onset.u, 2)
    ('divergence', 103.13)
    """

    type: str
    U_mps: float
    u: float
    f_hz: float

    def to_dict(self) -> dict:
        """JSON-ready ``{"type", "U_mps", "u", "f_hz"}``.

        Examples
        --------
        >>> from trainss.waves import WaveOnset
        >>> WaveOnset("flutter", 300.0, 87.1, 0.5).to_dict()["type"]
        'flutter'
        """
        return {"type": self.type, "U_mps": self.U_mps, "u": self.u, "f_hz": self.f_hz}


@dataclass(frozen=True, eq=False)
class WaveLoci:
    """omega of the 2 d branches at one k versus the train speed.

    Attributes
    ----------
    k : float
        Phase change per car, rad.
    speeds : ndarray, shape (n_U,)
        Train speeds U, m/s.
    omega : ndarray, shape (n_U, 2 d), complex
        Angular frequencies, rad/s: branches 2n - 2, 2n - 1 Mode n (as in
        `Dispersion`) as identified by their shape (a bogie car: their
        frequency) at the lowest speed, each pair ordered by
        Re(omega) there, then followed continuously in U by eigenvector
        similarity. Through an avoided crossing (veering, caused by the
        gyroscopic coupling) a branch stays continuous while its shape changes
        character, so a label names the branch's shape at the lowest speed.
    onsets : tuple of WaveOnset
        Every loss of stability inside the speed range, slowest first.
    k0 : float
        Reference stiffness of the dimensionless view, N/m.
    velocity_scale, time_scale : float
        V0 (m/s) and Omega0 (1/s) for that k0: u = U/V0, omega_bar = omega/Omega0.
    mode : ndarray, shape (2 d,)
        Mode number of each branch (1, 1, 2, 2, ...).
    kind : tuple of str
        Per branch, as `Dispersion.kind` (at the lowest speed).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset, wave_loci
    >>> loci = wave_loci(preset("sakuma2008-table1-air"), np.pi, [0.0, 100.0], k0=1e4)
    >>> loci.omega_dimensionless[0].real.round(3)
    array([ 2.283, -2.283,  2.751, -2.751])
    """

    k: float
    speeds: np.ndarray
    omega: np.ndarray
    onsets: tuple[WaveOnset, ...]
    k0: float
    velocity_scale: float
    time_scale: float
    mode: np.ndarray = field(default_factory=BRANCH_MODES.copy)
    kind: tuple[str, ...] = BRANCH_KINDS

    @property
    def u(self) -> np.ndarray:
        """Dimensionless speeds U/V0."""
        return self.speeds / self.velocity_scale

    @property
    def omega_dimensionless(self) -> np.ndarray:
        """omega/Omega0 (Part 2's omega), shape (n_U, 2 d)."""
        return self.omega / self.time_scale

    def to_dict(self) -> dict:
        """The JSON of ``trainss loci``: ``{"k", "k0", "onsets"}``.

        Examples
        --------
        >>> from trainss import preset, wave_loci
        >>> wave_loci(preset("sakuma2008-table1-air"), 1.0, [0.0, 10.0]).to_dict()["onsets"]
        []
        """
        return {"k": self.k, "k0": self.k0, "onsets": [o.to_dict() for o in self.onsets]}

    def to_xarray(self):
        """The loci as an `xarray.Dataset` over (U, branch).

        Examples
        --------
        >>> from trainss import preset, wave_loci
        >>> ds = wave_loci(preset("sakuma2008-table1-air"), 1.0, [0.0, 10.0]).to_xarray()
        >>> ds["omega_re"].shape
        (2, 4)
        """
        import xarray as xr

        dims = ("U", "branch")
        return xr.Dataset(
            {"omega_re": (dims, self.omega.real, {"units": "rad/s"}),
             "omega_im": (dims, self.omega.imag, {"units": "rad/s"})},
            coords={"U": ("U", self.speeds, {"units": "m/s"}), "u": ("U", self.u, {"units": "1"}),
                    "branch": np.arange(self.omega.shape[1]), "mode": ("branch", self.mode),
                    "kind": ("branch", list(self.kind))},
            attrs={"k": self.k, "k0": self.k0})

    def plot(self, **kwargs: Any):
        """Draw Re and Im of omega versus u (`plots.plot_wave_loci`).

        Parameters
        ----------
        **kwargs
            Keyword arguments of `trainss.plots.plot_wave_loci` (``ax``,
            ``dimensionless``); an unknown one is a ``TypeError``.

        Returns
        -------
        control.ControlPlot
            ``axes`` (2, 1): Re omega and Im omega.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import preset, wave_loci
        >>> wave_loci(preset("sakuma2008-table1-air"), 1.0, [0.0, 10.0]).plot().axes.shape
        (2, 1)
        """
        return plot_wave_loci(self, **kwargs)


def _cells_versus_speed(params, k: float, speeds: np.ndarray, without) -> tuple[BlochBlocks, Roots]:
    blocks = [bloch_blocks(params.replace(U=float(U)), without=without) for U in speeds]
    C = np.concatenate([b.damping(k) for b in blocks])
    K = np.concatenate([b.stiffness(k) for b in blocks])
    return blocks[0], solve_cells(blocks[0].M, C, K)


def _growth(params, k: float, U: float, without) -> tuple[float, np.ndarray]:
    """Largest -Im(omega) less a round-off margin, and the roots."""
    _, roots = _cells_versus_speed(params, k, np.array([U]), without)
    omega = roots.omega[0]
    return float(np.max(-omega.imag) - GROWTH_ROUND_OFF * np.max(np.abs(omega))), omega


def _onset(params, k: float, lo: float, hi: float, without, velocity_scale: float) -> WaveOnset:
    while hi - lo > 1e-9 * hi:
        mid = 0.5 * (lo + hi)
        if _growth(params, k, mid, without)[0] > 0:
            hi = mid
        else:
            lo = mid
    _, omega = _growth(params, k, hi, without)
    growth = -omega.imag
    # of roots growing equally fast (a +-Re(omega) pair at k = 0 or pi) report the one with Re(omega) >= 0
    tied = growth >= growth.max() - 1e-12 * np.abs(omega).max()
    critical = omega[tied][int(np.argmax(omega[tied].real))]
    oscillatory = abs(critical.real) > DIVERGENCE_FREQUENCY_FRACTION * np.max(np.abs(omega.real))
    return WaveOnset(type="flutter" if oscillatory else "divergence", U_mps=float(hi), u=float(hi / velocity_scale),
                 f_hz=float(critical.real / (2 * math.pi)))


def wave_loci(params: TrainParameters, k: float, speeds: ArrayLike, *, k0: float | None = None,
              without: Iterable[str] | str = ()) -> WaveLoci:
    """omega versus speed at fixed k, and the onsets of instability.

    A root with Im(omega) < 0 grows in time. An onset is a speed where the
    largest growth rate crosses zero from below; it is located by bisection
    to 1e-9 relative and called divergence when the critical root is
    non-oscillatory (|Re omega| below 5 % of the largest |Re omega|, the
    case where the backward wave's Re(omega) has reached zero, Part 2 Fig. 8)
    and flutter otherwise.

    Parameters
    ----------
    params : TrainParameters
        The train (identical cars); its ``U`` is replaced by each speed.
    k : float
        Phase change per car in [-pi, pi], rad.
    speeds : array_like
        Strictly monotonic train speeds U >= 0, m/s (scanned, and returned,
        in ascending order).
    k0 : float, optional
        Reference stiffness (N/m) of the reported u = U/V0; default k_b.
        Part 2 uses 1.0e4 N/m for Fig. 8.
    without : str or iterable of str
        Term groups to switch off (`trainss.model`).

    Returns
    -------
    WaveLoci

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset, wave_loci
    >>> loci = wave_loci(preset("sakuma2008-table1-air"), 0.1 * np.pi, np.arange(0, 500, 50.0), k0=1e4)
    >>> [(o.type, round(o.u, 1)) for o in loci.onsets]
    [('divergence', 108.4)]
    """
    check_params(params)
    if np.ndim(k) != 0:
        raise InputError(f"k must be one number in [-pi, pi] (rad per car); got an array of shape {np.shape(k)}")
    k = float(check_k(k)[0])
    speeds = speed_scan("speeds", speeds, min_size=1)
    groups = params.dimensionless(k0)
    uniform_car_length(params)
    blocks, roots = _cells_versus_speed(params, k, speeds, without)
    index = follow(roots.omega, roots.shapes, blocks.M)
    order, mode, kind = branch_labels(blocks, roots, index, at_first=True)
    roots = reorder(roots, index[:, order])
    margin = GROWTH_ROUND_OFF * np.abs(roots.omega).max(-1)
    unstable = (-roots.omega.imag).max(-1) - margin > 0
    starts = np.flatnonzero(~unstable[:-1] & unstable[1:])
    onsets = tuple(_onset(params, k, speeds[i], speeds[i + 1], without, groups.velocity_scale) for i in starts)
    return WaveLoci(k=k, speeds=speeds, omega=roots.omega, onsets=onsets, k0=groups.k0,
                    velocity_scale=groups.velocity_scale, time_scale=groups.time_scale, mode=mode, kind=kind)
