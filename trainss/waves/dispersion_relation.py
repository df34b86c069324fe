"""Free waves at real k: the branches of the dispersion relation (`dispersion`) and their pass bands
(`bands`), with the branch numbering every result of `trainss.waves` shares."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from .._arguments import check_params
from .._branches import (
    Roots,
    cells_at,
    energy_shares,
    follow,
    gather,
    lateral_fraction,
    mode_order,
    pair_modes,
    reorder,
)
from .._checks import real_points
from ..errors import InputError
from ..model import BlochBlocks, bloch_blocks
from ..parameters import TrainParameters
from ..plots import plot_dispersion

__all__ = ["Dispersion", "dispersion", "Band", "Bands", "bands"]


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

# a sign change of c_gp or c_ph - c_gp is searched for only above this fraction of l_car |omega|
# (the slope formula's round-off is some 1e-15 of it), and only where there are few of them
_SIGN_ROUND_OFF = 1e-9
_MAX_SIGN_CHANGES = 8
_BAND_GRID = 1025  # grid points on [0, pi]; edges are then solved for, not read off the grid


# ---- input checks ---------------------------------------------------------------------------
def check_k(k: ArrayLike) -> np.ndarray:
    """Phase changes per car in [-pi, pi] (rad); a few ulp beyond +-pi are clipped onto it."""
    edge = math.pi * (1 + 1e-12)
    return np.clip(real_points("k", k, low=-edge, high=edge, unit="rad per car"), -math.pi, math.pi)


def uniform_car_length(params: TrainParameters) -> float:
    check_params(params)
    if not params.is_uniform:
        raise InputError("the infinite train needs identical cars and joints; "
                         "per-car or per-joint tuples were given")
    assert not isinstance(params.car_length, tuple)  # is_uniform: no per-car tuple is left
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
        if self.mass is None:  # a Dispersion built by hand, without the cell's mass block
            raise InputError("energy_fraction needs the cell's mass block M: give Dispersion(..., mass=M)")
        return energy_shares(self.shapes, self.mass)

    @property
    def body_energy_fraction(self) -> np.ndarray:
        """The share of each wave's kinetic energy in the car body (y, alpha, phi), shape (n_k, 2 d).

        1 for the paper's car; for a bogie car the rest is in the frames.
        """
        body = np.array([coordinate_family(name) in BODY_COORDINATES for name in self.coordinates])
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


def coordinate_family(name: str) -> str:
    """A cell coordinate's family: its name before any ``[front]``/``[rear]``."""
    return name.split("[")[0]


def branch_labels(blocks: BlochBlocks, roots: Roots, index: np.ndarray, at_first: bool, general: bool = False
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
    coordinates = blocks.coordinates
    assert coordinates is not None  # BlochBlocks.__post_init__ fills it in
    share = np.stack([character[:, [COORDINATE_KINDS[coordinate_family(name)] == kind
                                    for name in coordinates]].sum(-1)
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
    labels, mode, kind = branch_labels(blocks, roots, index, at_first=False, general=general)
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
    assert blocks.coordinates is not None  # BlochBlocks.__post_init__ fills it in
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
    k = check_k(k)
    car_length = uniform_car_length(params)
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
                         if coordinate_family(name) in BODY_COORDINATES))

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
    car_length = uniform_car_length(params)
    blocks = bloch_blocks(params, without=without)
    k = np.linspace(-math.pi, math.pi, 2 * _BAND_GRID - 1)
    grid = _dispersion_from_blocks(blocks, k, car_length)
    return Bands(bands=tuple(_band(_Branch(blocks, car_length, grid, index), grid, index)
                             for index in range(0, grid.omega.shape[1], 2)))
