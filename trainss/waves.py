"""Free waves in the infinite train: dispersion, bands, decaying waves, loci.

The infinite train is periodic with one car per cell. With the Bloch form
q_j = Q exp(i(omega t - k j)) of the unit-cell blocks of `trainss.model.bloch_blocks`
(k: phase change per car, rad; omega in rad/s), free waves satisfy

    D(omega, k) Q = [-omega^2 M + i omega C + K_0 + K_- e^{ik} + K_+ e^{-ik}] Q = 0.

A wave with Re(omega) > 0 and k > 0 travels in +x, from the head toward the tail
(the direction in which the air flows relative to the train). Velocities use the
dimensional wavenumber kappa = k / l_car: c_ph = Re(omega)/kappa and
c_gp = d Re(omega)/d kappa, in m/s. Nothing here re-types the equations of
motion: every matrix comes from `bloch_blocks` (infinite train) or
`trainss.model.assemble` (finite train).

The unit cell is a car: the paper's (d = 2 coordinates y, alpha) or a bogie
car's body with its frames (`trainss.BogieTrainParameters`: d = 7, a body's y,
alpha, phi and two frames' y_b, psi_b; 5 with Jacobs bogies, a body and the
shared frame behind it; fewer with ``roll=False`` or ``bogies="fixed"``). The
cell has 2 d branches, two per mode (the wave travelling either way).

Branch order, shared by every result of this module: branches 2n - 2 and 2n - 1
are Mode n. Branches are followed continuously along k (or along the speed in
`wave_loci`) by the similarity of their eigenvectors (modal assurance
criterion). For the paper's car Mode 1 is translational and Mode 2 rotational
(yaw): a pair is Mode 1 when its lateral kinetic-energy fraction, averaged along
the curve (at the lowest speed for `wave_loci`), exceeds that of the other pair.
For any other cell each mode is named after the coordinates that hold most of its
kinetic energy (`COORDINATE_KINDS`: lateral, yaw, bogie lateral, bogie yaw), and
the modes are numbered by kind in that order, then by frequency (the forward
branch's Re(omega) averaged along the curve, or at the lowest speed).

Numerics: for the paper's car det D = 0 is a quartic in s = i omega, solved in
closed form for a batch of k at once; any other cell is solved as the
eigenvalues of its 2d x 2d first-order matrix, batched over k. The branches are
followed by eigenvector similarity, in the private module `trainss._branches`.
Part 2's Eq. (7) is the same quartic (a test compares them), and the
eigenvalue route gives the quartic's roots on the paper's car (a test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike

from ._arguments import check_params
from ._branches import (Roots, cells_at, energy_shares, follow, gather, lateral_fraction, mode_order, pair_modes,
                        reorder, solve_cells)
from ._checks import real_points, speed_scan
from .errors import InputError
from .model import BlochBlocks, bloch_blocks
from .parameters import TrainParameters
from .plots import plot_dispersion, plot_wave_loci

__all__ = ["Dispersion", "dispersion", "Band", "Bands", "bands", "Wavenumbers", "wavenumbers",
           "WaveOnset", "WaveLoci", "wave_loci"]

MODE_KINDS = {1: "translational", 2: "rotational"}
BRANCH_MODES = np.array([1, 1, 2, 2])
BRANCH_KINDS = tuple(MODE_KINDS[int(m)] for m in BRANCH_MODES)
COORDINATE_KINDS = {"y": "lateral", "phi": "lateral", "alpha": "yaw", "y_b": "bogie lateral", "psi_b": "bogie yaw"}
"""The kinds of the modes of a bogie car's cell, in the order their modes are numbered, and the
coordinates (by their names before any ``[front]``/``[rear]``) that make each: a mode is of the kind
holding the largest share of its kinetic energy, averaged along the curve. The body's y and phi
are both its lateral motion (a body point at height h moves by y + (h - h_cg) phi): its lateral
modes are the sways, lateral and roll coupled."""
BODY_COORDINATES = ("y", "alpha", "phi")
"""The coordinate families of the car body (the rest are the bogie frames')."""
NEPER_DB = 20.0 / math.log(10.0)  # dB per neper (amplitude)
# an onset's critical root counts as non-oscillatory (divergence) below this fraction of the
# largest |Re omega| at the onset
DIVERGENCE_FREQUENCY_FRACTION = 0.05
# growth rates below this fraction of |omega| are round-off of a marginally stable (undamped) root
GROWTH_ROUND_OFF = 1e-12
# a sign change of c_gp or c_ph - c_gp is searched for only above this fraction of l_car |omega|
# (the slope formula's round-off is some 1e-15 of it), and only where there are few of them
_SIGN_ROUND_OFF = 1e-9
_MAX_SIGN_CHANGES = 8
_BAND_GRID = 1025  # grid points on [0, pi]; edges are then solved for, not read off the grid


# ---- input checks ---------------------------------------------------------------------------
def _check_k(k: ArrayLike) -> np.ndarray:
    """Phase changes per car in [-pi, pi] (rad); a few ulp beyond +-pi are clipped onto it."""
    edge = math.pi * (1 + 1e-12)
    return np.clip(real_points("k", k, low=-edge, high=edge, unit="rad per car"), -math.pi, math.pi)


def _car_length(params: TrainParameters) -> float:
    check_params(params)
    if not params.is_uniform:
        raise InputError("the infinite train needs identical cars and joints; "
                         "per-car or per-joint tuples were given")
    return float(params.car_length)


# ---- dispersion -----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Dispersion:
    """Free waves of the infinite train at real phase changes k.

    Attributes
    ----------
    k : ndarray, shape (n_k,)
        Phase change per car, rad, in [-pi, pi].
    omega : ndarray, shape (n_k, 2 d), complex
        Angular frequencies, rad/s; Im(omega) > 0 is a decaying wave in time.
        Branches 2n - 2 and 2n - 1 are Mode n (the paper's car: Mode 1
        translational, Mode 2 rotational; a bogie car: by kind, then
        frequency); in each mode the branch with the larger Re(omega) first,
        at every k.
    group_velocity : ndarray, shape (n_k, 2 d)
        c_gp = l_car Re(d omega/dk), m/s, from the eigenvectors (closed form).
    shapes : ndarray, shape (n_k, 2 d, d), complex
        Wave shapes Q over the cell's `coordinates` (m, rad), unit
        kinetic-energy norm (Q^H M Q = 1).
    car_length : float
        l_car, m (kappa = k / l_car).
    mode : ndarray, shape (2 d,)
        Mode number of each branch (1, 1, 2, 2, ...).
    kind : tuple of str
        Per branch: ``"translational"`` or ``"rotational"`` for the paper's
        car; for a bogie car ``"lateral"`` (the body's sways, y and phi),
        ``"yaw"``, ``"bogie lateral"`` or ``"bogie yaw"`` (`COORDINATE_KINDS`).
    coordinates : tuple of str
        The cell's coordinates (`trainss.model.BlochBlocks.coordinates`).
    mass : ndarray, shape (d, d)
        The cell's mass block M (kg, kg m^2), which `energy_fraction` weighs
        the shapes with.

    Examples
    --------
    >>> from trainss import dispersion, preset
    >>> d = dispersion(preset("sakuma2008-table1-vacuum"), [0.0, 3.14159])
    >>> d.f_hz[:, 0].round(4)
    array([0.6924, 0.7114])
    >>> d.kind
    ('translational', 'translational', 'rotational', 'rotational')

    A bogie car's cell: a body (y, alpha, phi) and two frames, seven modes.

    >>> b = dispersion(preset("hs-bogie"), [0.0, 3.14159])
    >>> b.omega.shape, b.kind[::2]
    ((2, 14), ('lateral', 'lateral', 'yaw', 'bogie lateral', 'bogie lateral', 'bogie yaw', 'bogie yaw'))
    >>> b.body_energy_fraction[0, ::2].round(3)
    array([1.   , 1.   , 1.   , 0.008, 0.006, 0.005, 0.   ])
    """

    k: np.ndarray
    omega: np.ndarray
    group_velocity: np.ndarray
    shapes: np.ndarray
    car_length: float
    mode: np.ndarray = field(default_factory=BRANCH_MODES.copy)
    kind: tuple[str, ...] = BRANCH_KINDS
    coordinates: tuple[str, ...] = ("y", "alpha")
    mass: np.ndarray | None = None

    @property
    def energy_fraction(self) -> np.ndarray:
        """Each coordinate's share of each wave's kinetic energy, shape (n_k, 2 d, d).

        Re(conj(Q_i) (M Q)_i) of the unit-norm shapes: the shares add up to 1
        (the fluid's added mass, which couples a bogie car's y and phi, splits
        its part between them).
        """
        return energy_shares(self.shapes, self.mass)

    @property
    def body_energy_fraction(self) -> np.ndarray:
        """The share of each wave's kinetic energy in the car body (y, alpha, phi), shape (n_k, 2 d).

        1 for the paper's car; for a bogie car the rest is in the frames.
        """
        body = np.array([_family(name) in BODY_COORDINATES for name in self.coordinates])
        return self.energy_fraction[..., body].sum(-1)

    @property
    def f_hz(self) -> np.ndarray:
        """Re(omega)/(2 pi), Hz, shape (n_k, 2 d)."""
        return self.omega.real / (2 * math.pi)

    @property
    def wavenumber(self) -> np.ndarray:
        """kappa = k / l_car, rad/m, shape (n_k,)."""
        return self.k / self.car_length

    @property
    def wavelength(self) -> np.ndarray:
        """lambda = 2 pi l_car / |k|, m (inf at k = 0), shape (n_k,)."""
        with np.errstate(divide="ignore"):
            return 2 * math.pi * self.car_length / np.abs(self.k)

    @property
    def phase_velocity(self) -> np.ndarray:
        """c_ph = Re(omega)/kappa, m/s (+: toward the tail; +-inf at k = 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.omega.real / self.wavenumber[:, None]

    @property
    def amplitude_ratio(self) -> np.ndarray:
        """l* |alpha| / |y|: yaw over lateral amplitude at the car ends (Fig. 4a)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return 0.5 * self.car_length * np.abs(self.shapes[..., 1]) / np.abs(self.shapes[..., 0])

    def to_xarray(self):
        """The curves as an `xarray.Dataset` over (k, branch, coordinate).

        Examples
        --------
        >>> from trainss import dispersion, preset
        >>> ds = dispersion(preset("sakuma2008-table1-vacuum"), [0.5, 1.0]).to_xarray()
        >>> sorted(ds.sizes.items())
        [('branch', 4), ('coordinate', 2), ('k', 2)]
        """
        import xarray as xr

        dims = ("k", "branch")
        data = {
            "omega_re": (dims, self.omega.real, {"units": "rad/s"}),
            "omega_im": (dims, self.omega.imag, {"units": "rad/s"}),
            "f_hz": (dims, self.f_hz, {"units": "Hz"}),
            "phase_velocity": (dims, self.phase_velocity, {"units": "m/s"}),
            "group_velocity": (dims, self.group_velocity, {"units": "m/s"}),
            "amplitude_ratio": (dims, self.amplitude_ratio, {"units": "1"}),
            "energy_fraction": (dims + ("coordinate",), self.energy_fraction, {"units": "1"}),
        }
        coords = {"k": ("k", self.k, {"units": "rad per car"}), "branch": np.arange(self.omega.shape[1]),
                  "coordinate": list(self.coordinates),
                  "mode": ("branch", self.mode), "kind": ("branch", list(self.kind)),
                  "wavelength": ("k", self.wavelength, {"units": "m"})}
        return xr.Dataset(data, coords=coords, attrs={"car_length_m": self.car_length})

    def plot(self, **kwargs: Any):
        """Draw f(k), c_ph and c_gp (`plots.plot_dispersion`).

        Parameters
        ----------
        **kwargs
            Keyword arguments of `trainss.plots.plot_dispersion` (``ax``,
            ``abscissa``); an unknown one is a ``TypeError``.

        Returns
        -------
        control.ControlPlot
            ``axes`` (3, 1): f, c_ph and c_gp.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import dispersion, preset
        >>> dispersion(preset("sakuma2008-table1-vacuum"), [0.5, 1.0]).plot().axes.shape
        (3, 1)
        """
        return plot_dispersion(self, **kwargs)


def _family(name: str) -> str:
    """A cell coordinate's family: its name before any ``[front]``/``[rear]``."""
    return name.split("[")[0]


def _labels(blocks: BlochBlocks, roots: Roots, index: np.ndarray, at_first: bool, general: bool = False
            ) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """The order of followed branches (m,), and each branch's mode number and kind.

    ``index`` (n, m) follows the branches of ``roots`` (`trainss._branches.follow`).
    The paper's car: Mode 1 translational, Mode 2 rotational by their lateral
    fraction (`mode_order`); any other cell, or this one with ``general``:
    pairs of one character numbered by frequency (`pair_modes`), named by
    `COORDINATE_KINDS`.
    """
    if blocks.size == 2 and not general:
        order = mode_order(gather(roots.omega[:1], index[:1]), gather(lateral_fraction(roots.shapes, blocks.M), index),
                           at_first=at_first)
        return order, BRANCH_MODES.copy(), BRANCH_KINDS
    shares = energy_shares(gather(roots.shapes, index), blocks.M)
    pairs = pair_modes(gather(roots.omega, index), shares, at_first=at_first).reshape(-1, 2)  # by frequency
    character = (shares[0] if at_first else shares.mean(0))[pairs[:, 0]]  # (modes, d), forward branches
    kinds = list(dict.fromkeys(COORDINATE_KINDS.values()))
    share = np.stack([character[:, [COORDINATE_KINDS[_family(name)] == kind for name in blocks.coordinates]].sum(-1)
                      for kind in kinds], -1)
    kind = np.argmax(share, axis=-1)
    by_kind = np.argsort(kind, kind="stable")
    names = [kinds[i] for i in kind[by_kind] for _ in range(2)]
    return pairs[by_kind].ravel(), np.repeat(np.arange(1, blocks.size + 1), 2), tuple(names)


def _dispersion_from_blocks(blocks: BlochBlocks, k: np.ndarray, car_length: float, general: bool = False
                            ) -> Dispersion:
    order = np.argsort(k, kind="stable")
    ascending = bool(np.all(order[1:] > order[:-1]))
    roots = cells_at(blocks, k if ascending else k[order], general=general)
    index = follow(roots.omega, roots.shapes, blocks.M, general=general)
    labels, mode, kind = _labels(blocks, roots, index, at_first=False, general=general)
    index = index[:, labels]
    # within each mode, the larger Re(omega) first at every k (the two only meet where Re omega = 0)
    real = gather(np.ascontiguousarray(roots.omega.real), index)
    for first in range(0, index.shape[1], 2):
        swap = real[:, first] < real[:, first + 1]
        index[swap, first:first + 2] = index[swap][:, [first + 1, first]]
    if not ascending:
        rows = np.empty_like(order)
        rows[order] = np.arange(order.size)
        index = index[rows]
        roots = Roots(roots.omega[rows], roots.shapes[rows], roots.domega_dk[rows])
    roots = reorder(roots, index)
    slope = _multiple_root_slopes(blocks, k, roots.omega, roots.domega_dk, general)
    return Dispersion(k=k, omega=roots.omega, group_velocity=car_length * slope.real,
                      shapes=roots.shapes, car_length=car_length, mode=mode, kind=kind,
                      coordinates=blocks.coordinates, mass=blocks.M)


def _multiple_root_slopes(blocks: BlochBlocks, k: np.ndarray, omega: np.ndarray, slope: np.ndarray,
                          general: bool = False) -> np.ndarray:
    """d omega/dk (n, 2 d) of followed branches, with the eigenvector formula's 0/0 filled in.

    At a multiple root (e.g. all four roots at omega = 0 when no spring holds
    the train, k_f = k_b = k_eta = k_theta = 0) the formula is 0/0; there the
    slope is the central difference of the followed branch between its grid
    neighbours, or between roots solved at k -+ 1e-6 when k is one point.
    For branches that stay at omega = 0 it is 0, their exact value.
    """
    bad = ~np.isfinite(slope)
    if not bad.any():
        return slope
    slope = slope.copy()
    order = np.argsort(k, kind="stable")
    if k.size >= 2:
        ks, ws = k[order], omega[order]
        with np.errstate(invalid="ignore", divide="ignore"):
            difference = np.gradient(ws, ks, axis=0) if np.all(np.diff(ks) > 0) else None
        if difference is not None:
            rows = np.empty_like(order)
            rows[order] = np.arange(order.size)
            slope[bad] = difference[rows][bad]
            return slope
    step = 1e-6
    for i, j in zip(*np.nonzero(bad)):
        sides = cells_at(blocks, np.array([k[i] - step, k[i] + step]), general=general).omega
        nearest = [side[np.argmin(np.abs(side - omega[i, j]))] for side in sides]
        slope[i, j] = (nearest[1] - nearest[0]) / (2 * step)
    return slope


def dispersion(params: TrainParameters, k: ArrayLike, *, without: Iterable[str] | str = ()) -> Dispersion:
    """Frequencies and velocities of the free waves at real k.

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train (identical cars; ``n_cars`` is ignored). A bogie train's
        unit cell is a body with its bogie frames (`Dispersion`).
    k : array_like
        Phase changes per car in [-pi, pi], rad (k > 0 with Re omega > 0 is
        a wave travelling toward the tail).
    without : str or iterable of str
        Term groups to switch off (`trainss.model`), e.g. ``"coriolis"`` or
        ``"fluid_damping"`` for Part 2 Fig. 7.

    Returns
    -------
    Dispersion
        The 2 d branches at every k, d the cell's coordinates (four for the
        paper's car; see `Dispersion` for their order).

    Notes
    -----
    The roots at -k are -conj of those at k (the blocks are real), so a grid
    symmetric about k = 0, such as ``numpy.linspace(-pi, pi, n)``, is solved on
    its k >= 0 half and mirrored; its pairs need only agree to a few ulp.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import dispersion, preset
    >>> p = preset("sakuma2008-table1-vacuum", k_theta=3.0e7)
    >>> d = dispersion(p, np.pi)
    >>> round(float(d.phase_velocity[0, 0]), 2)  # Mode 1's slowest wave, m/s
    35.57
    """
    check_params(params)
    k = _check_k(k)
    car_length = _car_length(params)
    return _dispersion_from_blocks(bloch_blocks(params, without=without), k, car_length)


# ---- bands ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Band:
    """The pass band of one mode and its extreme velocities.

    Attributes
    ----------
    mode : int
        The mode number n (branches 2n - 2, 2n - 1 of `Dispersion`): the
        paper's car 1 (translational) or 2 (rotational); a bogie car 1..d by
        kind, then frequency.
    kind : str
        ``"translational"`` or ``"rotational"`` (the paper's car), or the
        coordinates holding most of the mode's kinetic energy (a bogie car,
        `COORDINATE_KINDS`: ``"lateral"``, the body's sways in y and phi,
        ``"yaw"``, ``"bogie lateral"``, ``"bogie yaw"``).
    f_min_hz, f_max_hz : float
        Band edges: extremes of Re(omega)/2pi over real k, Hz. With damping
        (mechanical or fluid) no wave propagates unattenuated and these are
        the extremes of the damped waves' frequencies.
    cph_min_mps : float
        Smallest phase velocity of the waves travelling toward the tail (+x,
        k > 0, Re omega > 0), m/s; the speed at which a force convected along
        the train (e.g. by the air flow) resonates with the slowest free wave.
    k_at_cph_min : float
        Phase change per car where ``cph_min_mps`` is reached, rad.
    cgp_max_mps : float
        Largest |c_gp| over the band (either direction), m/s.
    cph_min_backward_mps : float
        Smallest |c_ph| of the waves travelling toward the head (k < 0), m/s;
        equal to ``cph_min_mps`` without flow.
    k_at_cph_min_backward : float
        Where ``cph_min_backward_mps`` is reached, rad (negative).
    coordinates : tuple of str
        The unit cell's coordinates (`trainss.model.BlochBlocks.coordinates`).
    energy_fractions : tuple of float
        Each coordinate's share of the mode's kinetic energy (the branch with
        Re omega >= 0, averaged over the zone k in [-pi, pi]); they add up
        to 1. A bogie car's ``kind`` is the kind (front and rear frames
        together) with the largest share, and `body_energy_fraction` the
        body's.

    Examples
    --------
    >>> from trainss import bands, preset
    >>> b = bands(preset("sakuma2008-table1-vacuum", k_theta=3.0e7)).bands[0]
    >>> b.kind, round(b.f_min_hz, 4), round(b.f_max_hz, 4), round(b.cph_min_mps, 2)
    ('translational', 0.6924, 0.7114, 35.57)

    A bogie car's bands: the body's upper sway (lateral and roll) holds no
    energy in the frames, the frames' lateral mode almost none in the body.

    >>> b = bands(preset("hs-bogie")).bands
    >>> [(x.kind, round(x.body_energy_fraction, 3)) for x in (b[1], b[3])]
    [('lateral', 1.0), ('bogie lateral', 0.008)]
    >>> dict(zip(b[1].coordinates[:3], [round(x, 2) for x in b[1].energy_fractions[:3]]))
    {'y': 0.55, 'alpha': 0.07, 'phi': 0.38}
    """

    mode: int
    kind: str
    f_min_hz: float
    f_max_hz: float
    cph_min_mps: float
    k_at_cph_min: float
    cgp_max_mps: float
    cph_min_backward_mps: float
    k_at_cph_min_backward: float
    coordinates: tuple[str, ...] = ("y", "alpha")
    energy_fractions: tuple[float, ...] = ()

    @property
    def width_hz(self) -> float:
        """f_max_hz - f_min_hz."""
        return self.f_max_hz - self.f_min_hz

    @property
    def body_energy_fraction(self) -> float:
        """The share of the mode's kinetic energy in the car body (y, alpha, phi).

        1 for the paper's car; a bogie car's body modes are near 1 and its
        frame modes near 0 (the rest is in the frames).
        """
        return float(sum(share for name, share in zip(self.coordinates, self.energy_fractions)
                         if _family(name) in BODY_COORDINATES))

    def to_dict(self) -> dict:
        """The band as a JSON-ready dict.

        Examples
        --------
        >>> from trainss import bands, preset
        >>> sorted(bands(preset("sakuma2008-table1-vacuum")).bands[0].to_dict())[:4]
        ['body_energy_fraction', 'cgp_max_mps', 'cph_min_backward_mps', 'cph_min_mps']
        """
        return {"mode": self.mode, "kind": self.kind, "f_min_hz": self.f_min_hz, "f_max_hz": self.f_max_hz,
                "cph_min_mps": self.cph_min_mps, "k_at_cph_min": self.k_at_cph_min,
                "cgp_max_mps": self.cgp_max_mps, "cph_min_backward_mps": self.cph_min_backward_mps,
                "k_at_cph_min_backward": self.k_at_cph_min_backward,
                "energy_fractions": dict(zip(self.coordinates, self.energy_fractions)),
                "body_energy_fraction": self.body_energy_fraction}


@dataclass(frozen=True)
class Bands:
    """The pass bands of every mode (``bands[0]``: Mode 1).

    Attributes
    ----------
    bands : tuple of Band
        One `Band` per mode: the paper's car Mode 1 (translational), then
        Mode 2 (rotational); a bogie car its d modes by frequency.

    Examples
    --------
    >>> from trainss import bands, preset
    >>> b = bands(preset("sakuma2008-table1-vacuum", k_theta=3.0e7))
    >>> [round(x.f_max_hz, 4) for x in b.bands]
    [0.7114, 1.5086]
    """

    bands: tuple[Band, ...]

    def contains(self, f_hz: ArrayLike, rtol: float = 1e-9) -> np.ndarray:
        """True where a frequency (Hz) lies inside a pass band.

        Parameters
        ----------
        f_hz : array_like
            Frequencies, Hz.
        rtol : float
            Relative slack at the band edges (times the band's upper edge), so an
            edge computed to round-off counts as inside.

        Examples
        --------
        >>> from trainss import bands, preset
        >>> bands(preset("sakuma2008-table1-vacuum")).contains([0.70, 0.80]).tolist()
        [True, False]
        """
        f = np.asarray(f_hz, dtype=float)
        inside = np.zeros(f.shape, dtype=bool)
        for band in self.bands:
            slack = rtol * max(abs(band.f_max_hz), 1e-300)
            inside |= (f >= band.f_min_hz - slack) & (f <= band.f_max_hz + slack)
        return inside

    def to_dict(self) -> dict:
        """The JSON of ``trainss bands``: ``{"bands": [...]}``.

        Examples
        --------
        >>> from trainss import bands, preset
        >>> [b["mode"] for b in bands(preset("sakuma2008-table1-vacuum")).to_dict()["bands"]]
        [1, 2]
        """
        return {"bands": [band.to_dict() for band in self.bands]}


class _Branch:
    """One branch near a known curve, evaluated anywhere in k (for the solvers)."""

    def __init__(self, blocks: BlochBlocks, car_length: float, grid: Dispersion, branch: int):
        self.blocks, self.car_length = blocks, car_length
        self.grid_k, self.grid_omega = grid.k, grid.omega[:, branch]

    def at(self, k: float) -> tuple[complex, float]:
        """(omega, c_gp) of the root nearest to the interpolated grid curve."""
        guess = np.interp(k, self.grid_k, self.grid_omega.real) + 1j * np.interp(k, self.grid_k,
                                                                                  self.grid_omega.imag)
        roots = cells_at(self.blocks, np.array([k]))
        i = int(np.argmin(np.abs(roots.omega[0] - guess)))
        slope = _multiple_root_slopes(self.blocks, np.array([k]), roots.omega[:1, i:i + 1],
                                      roots.domega_dk[:1, i:i + 1])
        return complex(roots.omega[0, i]), float(self.car_length * slope[0, 0].real)

    def frequency(self, k: float) -> float:
        return self.at(k)[0].real

    def group(self, k: float) -> float:
        return self.at(k)[1]

    def phase_minus_group(self, k: float) -> float:
        omega, group = self.at(k)
        return self.car_length * omega.real / k - group


def _sign_changes(values: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Where ``values`` changes sign on the grid, ignoring values within round-off of zero.

    A value below `_SIGN_ROUND_OFF` times its ``scale`` is round-off (a
    non-propagating branch, Re omega = 0 to 1e-17, has a group velocity of
    noise that changes sign at every other grid point); it has no sign, so
    it starts no root search. A branch whose omega(k) is a few trigonometric
    terms in k has at most a handful of true sign changes: past
    `_MAX_SIGN_CHANGES` they are noise too, and none is refined (the grid's
    extremes still give the answer to grid accuracy).
    """
    signs = np.where(np.isfinite(values) & (np.abs(values) > _SIGN_ROUND_OFF * scale), np.sign(values), 0.0)
    changes = np.flatnonzero(signs[:-1] * signs[1:] < 0)
    return changes if changes.size <= _MAX_SIGN_CHANGES else changes[:0]


def _brent(f, a: float, b: float) -> float:
    """The root of f in [a, b] where the grid saw f change sign.

    Where the curve is flat to round-off (a band of zero width), the grid's sign
    change may be noise that f at a and b does not repeat (the grid's k < 0
    half is mirrored from k > 0, see `trainss._branches.cells_at`); the end of smaller |f| is
    then the answer.
    """
    fa, fb = f(a), f(b)
    if np.sign(fa) * np.sign(fb) > 0:
        return float(a if abs(fa) <= abs(fb) else b)
    return float(scipy.optimize.brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def _band(branch: _Branch, grid: Dispersion, index: int) -> Band:
    k = grid.k
    freq = grid.omega[:, index].real
    group = grid.group_velocity[:, index]
    speed_scale = grid.car_length * np.abs(grid.omega[:, index])  # l_car |omega|, m/s
    # band edges: the ends of the zone, k = 0, and every stationary point of Re omega(k)
    candidates = [-math.pi, 0.0, math.pi, float(k[np.argmin(freq)]), float(k[np.argmax(freq)])]
    candidates += [_brent(branch.group, k[i], k[i + 1]) for i in _sign_changes(group, speed_scale)]
    values = np.array([branch.frequency(x) for x in candidates])
    # slowest waves in each direction: at k = +-pi or where c_ph = c_gp
    cph_min = []
    for side in (1, -1):
        on_side = side * k > 0
        ks, phase = k[on_side], grid.car_length * freq[on_side] / np.abs(k[on_side])
        options = [side * math.pi, float(ks[np.argmin(phase)])]
        diff = phase - side * group[on_side]
        scale = speed_scale[on_side] * (1 + 1 / np.abs(ks))  # of c_ph = l Re(omega)/|k| and of c_gp
        options += [_brent(branch.phase_minus_group, ks[i], ks[i + 1]) for i in _sign_changes(diff, scale)]
        speeds = [branch.car_length * branch.frequency(x) / abs(x) for x in options]
        best = int(np.argmin(speeds))
        cph_min.append((float(speeds[best]), float(options[best])))
    # fastest energy transport: refine the grid maximum of |c_gp|
    i = int(np.argmax(np.abs(group)))
    lo, hi = k[max(i - 1, 0)], k[min(i + 1, k.size - 1)]
    found = scipy.optimize.minimize_scalar(lambda x: -abs(branch.group(x)), bounds=(lo, hi), method="bounded",
                                           options={"xatol": 1e-13})
    cgp_max = max(abs(group[i]), -float(found.fun))
    return Band(mode=int(grid.mode[index]), kind=grid.kind[index], f_min_hz=float(values.min()) / (2 * math.pi),
                f_max_hz=float(values.max()) / (2 * math.pi), cph_min_mps=cph_min[0][0],
                k_at_cph_min=cph_min[0][1], cgp_max_mps=float(cgp_max),
                cph_min_backward_mps=cph_min[1][0], k_at_cph_min_backward=cph_min[1][1],
                coordinates=grid.coordinates,
                energy_fractions=tuple(float(x) for x in grid.energy_fraction[:, index].mean(0)))


def bands(params: TrainParameters, *, without: Iterable[str] | str = ()) -> Bands:
    """Pass bands of every mode, exact edges, extreme velocities.

    For each mode, the branch with Re(omega) >= 0 is followed over the whole
    zone k in [-pi, pi] (its k < 0 half is the mirror image of the other
    branch). The band edges are the extremes of Re(omega)/2pi, solved for at
    the zone ends and at the stationary points of omega(k) (where c_gp = 0);
    the smallest phase velocity is solved for at k = +-pi and where
    c_ph = c_gp. With flow the two directions differ: ``cph_min_mps`` is for
    waves travelling toward the tail (+x, with the air), and
    ``cph_min_backward_mps`` for those travelling toward the head.

    A bogie train has a band per mode of its cell (a body with its frames,
    `dispersion`), each with the share of its kinetic energy in the body and
    its dominant coordinate (`Band`). Its frames touch their neighbours only
    through the body, so their bands are nearly flat (docs/model.md, The
    infinite bogie train).

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train (identical cars).
    without : str or iterable of str
        Term groups to switch off (`trainss.model`).

    Returns
    -------
    Bands

    Examples
    --------
    >>> from trainss import bands, preset
    >>> b = bands(preset("sakuma2008-table1-vacuum", k_theta=3.0e7))
    >>> [(round(x.f_min_hz, 4), round(x.f_max_hz, 4)) for x in b.bands]
    [(0.6924, 0.7114), (0.9018, 1.5086)]
    """
    car_length = _car_length(params)
    blocks = bloch_blocks(params, without=without)
    k = np.linspace(-math.pi, math.pi, 2 * _BAND_GRID - 1)
    grid = _dispersion_from_blocks(blocks, k, car_length)
    return Bands(bands=tuple(_band(_Branch(blocks, car_length, grid, index), grid, index)
                             for index in range(0, grid.omega.shape[1], 2)))


# ---- decaying waves -------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Wavenumbers:
    """Complex phase changes per car of the waves at real omega.

    A wave q_j = Q exp(i(omega t - k j)) changes by z = e^{-ik} from car to
    car: Re(k) is the propagation constant (rad/car) and |Im(k)| = |ln|z||
    the attenuation constant (neper/car). Im(k) = +-inf marks a wave that
    vanishes within one car (z = 0 or infinity), as when k_theta = 0.

    The couplers act on the bodies only, so a cell has 2 b waves, b the
    body's coordinates (2 for the paper's car, 3 for a bogie car with roll):
    a bogie frame has no neighbour of its own.

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Angular frequencies, rad/s.
    k : ndarray, shape (n_omega, 2 b), complex
        The 2 b k at each omega, least attenuated first.
    car_length : float
        l_car, m.

    Examples
    --------
    >>> from trainss import preset, wavenumbers
    >>> w = wavenumbers(preset("sakuma2008-table1-vacuum"), [4.4, 5.0])  # 0.70 and 0.80 Hz
    >>> w.attenuation_db_per_car.round(2)
    array([ 0.  , 14.48])
    """

    omega: np.ndarray
    k: np.ndarray
    car_length: float

    @property
    def f_hz(self) -> np.ndarray:
        """omega/(2 pi), Hz."""
        return self.omega / (2 * math.pi)

    @property
    def propagation_constant(self) -> np.ndarray:
        """Re(k), rad per car, shape (n_omega, 2 b)."""
        return self.k.real

    @property
    def attenuation_constant(self) -> np.ndarray:
        """|Im(k)|, neper per car, shape (n_omega, 2 b)."""
        return np.abs(self.k.imag)

    @property
    def attenuation_db_per_car(self) -> np.ndarray:
        """Attenuation of the least attenuated wave, dB per car, shape (n_omega,).

        0 inside a pass band of an undamped train; the decay per car, far from
        the excitation, of the response of a long train in a stop band (without
        flow; with flow the two directions differ, `attenuation_toward_tail_db_per_car`).
        """
        return NEPER_DB * self.attenuation_constant.min(-1)

    @property
    def attenuation_toward_tail_db_per_car(self) -> np.ndarray:
        """Attenuation of the least attenuated wave that decays toward the tail, dB per car, shape (n_omega,).

        The waves with |z| <= 1 (Im k <= 0): far behind a force, toward the
        tail, a long train's response decays per car at this rate. With flow
        it differs from the rate toward the head
        (`attenuation_toward_head_db_per_car`); without, the two are equal.

        Examples
        --------
        >>> from trainss import preset, wavenumbers
        >>> w = wavenumbers(preset("hs-bogie"), [12.6])  # 2 Hz, at 300 km/h
        >>> w.attenuation_toward_tail_db_per_car.round(2), w.attenuation_toward_head_db_per_car.round(2)
        (array([24.07]), array([23.79]))
        """
        return self._attenuation_toward(-1)

    @property
    def attenuation_toward_head_db_per_car(self) -> np.ndarray:
        """Attenuation of the least attenuated wave that decays toward the head (|z| >= 1), dB per car."""
        return self._attenuation_toward(1)

    def _attenuation_toward(self, sign: int) -> np.ndarray:
        toward = np.where(sign * self.k.imag >= 0, self.attenuation_constant, np.inf)
        return NEPER_DB * toward.min(-1)


def wavenumbers(params: TrainParameters, omega: ArrayLike, *, without: Iterable[str] | str = ()) -> Wavenumbers:
    """Complex k of the waves at real omega (decaying waves).

    With z = e^{-ik}, z D(omega, k) = z^2 (K_+ + i omega C_+) + z (K_0 - omega^2 M
    + i omega C) + K_- + i omega C_- is a quadratic matrix polynomial in z; its roots are found as
    a generalised eigenproblem (QZ), which also handles a singular K_+
    (k_theta = 0 or k_eta = 0). Part 2 Eq. (8) is the same relation.

    For a bogie car the couplers reach only the b body coordinates of the
    neighbours, so the pencil is linearised in (Q_body, z Q) (size b + d, not
    2 d): its d - b infinite roots, a frame's lack of any neighbour, are
    structural and dropped, and the 2 b waves remain (with Jacobs bogies the
    shared frame also reaches the car behind, and the pencil is written in 1/z).

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train (identical cars).
    omega : array_like
        Real angular frequencies, rad/s.
    without : str or iterable of str
        Term groups to switch off (`trainss.model`).

    Returns
    -------
    Wavenumbers

    Examples
    --------
    >>> from trainss import preset, wavenumbers
    >>> w = wavenumbers(preset("sakuma2008-table1-vacuum"), [4.4])
    >>> round(float(w.propagation_constant[0, 0]), 4) != 0, float(w.attenuation_db_per_car[0])
    (True, 0.0)
    >>> wavenumbers(preset("hs-bogie"), [4.4]).k.shape  # a body's y, alpha, phi: six waves
    (1, 6)
    """
    check_params(params)
    omega = real_points("omega", omega, unit="rad/s")
    car_length = _car_length(params)
    blocks = bloch_blocks(params, without=without)
    body = np.array([_family(name) in BODY_COORDINATES for name in blocks.coordinates])
    # balance: unknowns (lengths, l* angles) and rows (forces, moments / l*), coefficients of order one
    half = 0.5 * car_length
    T = np.diag(np.where([_family(name).startswith("y") for name in blocks.coordinates], 1.0, 1.0 / half))
    size = np.abs(T @ blocks.K_0 @ T).max()
    scale = 1.0 / size if size > 0 else 1.0  # (no spring at all holds a free train)
    M, C, C_minus, C_plus, K_0, K_minus, K_plus = (
        scale * T @ m @ T for m in (blocks.M, blocks.C, blocks.C_minus, blocks.C_plus, blocks.K_0,
                                    blocks.K_minus, blocks.K_plus))
    # the coefficient that reaches only the body's columns is the z^0 one: in z, or (Jacobs) in 1/z;
    # a cell whose neighbours reach its frames either way is linearised in (Q, z Q)
    reaches_frames = [bool(np.any((K != 0) | (C != 0), axis=0)[~body].any())
                      for K, C in ((K_minus, C_minus), (K_plus, C_plus))]
    reversed_z = reaches_frames[0] and not reaches_frames[1]
    if reversed_z:
        K_minus, K_plus, C_minus, C_plus = K_plus, K_minus, C_plus, C_minus
    interface = np.flatnonzero(body if not all(reaches_frames) else np.ones_like(body))
    d, b = blocks.size, interface.size
    select = np.eye(d)[interface]  # Q -> Q_body
    k = np.empty((omega.size, 2 * b), dtype=complex)
    for n, w in enumerate(omega):
        with np.errstate(over="ignore", invalid="ignore"):
            middle = K_0 - w**2 * M + 1j * w * C
        if not np.all(np.isfinite(middle)):
            raise InputError(f"omega[{n}] = {w!r} rad/s is too large: omega^2 M overflows double precision")
        # (Q_body, z Q): z (Q_body) = select (z Q); z (K_+ + i w C_+)(z Q) = -(K_- + i w C_-) Q_body - middle (z Q)
        lhs = np.block([[np.zeros((b, b)), select], [-(K_minus + 1j * w * C_minus)[:, interface], -middle]])
        rhs = np.block([[np.eye(b), np.zeros((b, d))], [np.zeros((d, b)), K_plus + 1j * w * C_plus]])
        (alpha, beta) = scipy.linalg.eig(lhs, rhs, right=False, homogeneous_eigvals=True)
        if reversed_z:
            alpha, beta = beta, alpha
        with np.errstate(divide="ignore", invalid="ignore"):
            log_abs = np.log(np.abs(alpha)) - np.log(np.abs(beta))
        if d > b:  # a frame has no neighbour: d - b roots at z = infinity (in 1/z: at z = 0) whatever omega is
            kept = np.argsort(-log_abs if reversed_z else log_abs, kind="stable")[:2 * b]
            alpha, beta, log_abs = alpha[kept], beta[kept], log_abs[kept]
        angle = np.where((np.abs(alpha) > 0) & (np.abs(beta) > 0), -np.angle(alpha * np.conj(beta)), np.nan)
        # round-off of an undamped pass band leaves |z| = 1 +- 1e-15; that is a propagating wave
        log_abs = np.where(np.abs(log_abs) < 1e-12, 0.0, log_abs)
        row = np.empty(2 * b, dtype=complex)
        row.real, row.imag = angle, log_abs
        k[n] = row[np.lexsort((row.real, np.abs(log_abs)))]
    return Wavenumbers(omega=omega, k=k, car_length=car_length)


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
    k = float(_check_k(k)[0])
    speeds = speed_scan("speeds", speeds, min_size=1)
    groups = params.dimensionless(k0)
    _car_length(params)
    blocks, roots = _cells_versus_speed(params, k, speeds, without)
    index = follow(roots.omega, roots.shapes, blocks.M)
    order, mode, kind = _labels(blocks, roots, index, at_first=True)
    roots = reorder(roots, index[:, order])
    margin = GROWTH_ROUND_OFF * np.abs(roots.omega).max(-1)
    unstable = (-roots.omega.imag).max(-1) - margin > 0
    starts = np.flatnonzero(~unstable[:-1] & unstable[1:])
    onsets = tuple(_onset(params, k, speeds[i], speeds[i + 1], without, groups.velocity_scale) for i in starts)
    return WaveLoci(k=k, speeds=speeds, omega=roots.omega, onsets=onsets, k0=groups.k0,
                    velocity_scale=groups.velocity_scale, time_scale=groups.time_scale, mode=mode, kind=kind)

