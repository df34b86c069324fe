"""Eigenvalues of the finite train: natural modes, and stability versus speed.

`modes` lists the eigenvalues at one operating point. `eigen_loci` follows
every eigenvalue while one parameter (the speed by default) changes, keeping
each branch on its own mode by eigenvector similarity (the modal assurance
criterion, MAC), so branches do not swap where they come close or coalesce.
`onsets` finds every loss of stability in a speed range by bisection and
reports the critical mode with the energy that each term group of the model
feeds into it per cycle, which is the mechanism Part 1 of Sakuma, Paidoussis &
Price (2008) studies.

All eigenvalues are those of the first-order system x' = A x in SI units
(1/s): A(U) comes from the exact speed polynomial of `trainss.speed_model`
(or `trainss.model.first_order` for other parameters). The eigen-solves, the
one instability tolerance and the location of crossings by Newton's method
live in the private module `trainss._critical`, shared with
`trainss.stability_map`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize

from ._arguments import check_params
from ._checks import monotonic_grid, parameter_field, speed_scan
from ._critical import eigensystem, first_loss, losses, resolution_warning, stability_verdict, unstable_count
from ._limits import locus_bytes, require_memory
from ._threads import one_blas_thread
from .errors import InputError
from .model import TERM_GROUPS, assemble, coordinate_layout, first_order, resolve_terms, speed_model
from .parameters import TrainParameters
from .plots import plot_eigen_loci, plot_root_locus

__all__ = ["Modes", "modes", "EigenLoci", "eigen_loci", "Onset", "onsets", "first_onset", "ONSET_TYPES"]

ONSET_TYPES = ("flutter", "divergence", "unstable")


# ---- modes at one operating point -------------------------------------------------------
class _EigenvalueViews:
    """Frequency and damping ratio of an ``eigenvalues`` array (s, 1/s)."""

    eigenvalues: np.ndarray

    @property
    def f_hz(self) -> np.ndarray:
        """Damped frequency |Im s|/(2 pi), Hz (0 for real eigenvalues)."""
        return np.abs(self.eigenvalues.imag) / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """-Re(s)/|s| (1 for a real negative eigenvalue, negative when unstable)."""
        mag = np.abs(self.eigenvalues)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(mag > 0, -self.eigenvalues.real / np.where(mag > 0, mag, 1), 0.0)


@dataclass(frozen=True)
class Modes(_EigenvalueViews):
    """Eigenvalues of the N-car train, one per oscillatory pair.

    ``eigenvalues`` holds the member of each complex pair with positive
    imaginary part and every real eigenvalue, sorted by frequency.

    Attributes
    ----------
    eigenvalues : ndarray, complex
        Eigenvalues s (1/s) of x' = A x, one per mode as above.
    warning : str or None
        Set when the eigen-solve cannot resolve the real parts that decide
        stability (eps ||A||_1 above the instability tolerance, e.g. a field
        of 1e30): says by how much and which fields cause it.

    Examples
    --------
    >>> from trainss import modes, preset
    >>> m = modes(preset("sakuma2008-table2", n_cars=1))
    >>> bool(all(m.damping_ratio > 0)), m.warning
    (True, None)
    """

    eigenvalues: np.ndarray
    warning: str | None = None

    @property
    def stability(self) -> str:
        """'stable', 'marginal (...)' (undamped modes: real parts that are rounding of zero) or
        'unstable (...)', by the toolbox's one instability tolerance."""
        return stability_verdict(self.eigenvalues)

    def to_dict(self) -> dict:
        """JSON-ready dict of the modes, as ``trainss modes --json``.

        ``{"modes": [{"f_hz", "damping_ratio", "eigenvalue_re", "eigenvalue_im"}, ...],
        "stability": str, "warning": str or null}``

        Examples
        --------
        >>> from trainss import modes, preset
        >>> sorted(modes(preset("sakuma2008-table2", n_cars=1)).to_dict()["modes"][0])
        ['damping_ratio', 'eigenvalue_im', 'eigenvalue_re', 'f_hz']
        """
        return {"modes": [
            {"f_hz": float(f), "damping_ratio": float(z), "eigenvalue_re": float(s.real),
             "eigenvalue_im": float(s.imag)}
            for f, z, s in zip(self.f_hz, self.damping_ratio, self.eigenvalues)],
            "stability": self.stability, "warning": self.warning}


def _pair_representatives(eigs: np.ndarray) -> np.ndarray:
    scale = max(1.0, float(np.max(np.abs(eigs), initial=0.0)))
    real = np.abs(eigs.imag) <= 1e-9 * scale
    kept = np.concatenate([eigs[real].real.astype(complex), eigs[~real & (eigs.imag > 0)]])
    order = np.lexsort((kept.real, np.abs(kept.imag)))
    return kept[order]


def modes(params: TrainParameters, *, without: Iterable[str] | str = ()) -> Modes:
    """Eigenvalues of the finite train, sorted by frequency.

    Parameters
    ----------
    params : TrainParameters
        The train, at its speed U.
    without : iterable of str or str
        Term groups to drop (see `trainss.model.resolve_terms`).

    Examples
    --------
    >>> from trainss import modes, preset
    >>> m = modes(preset("sakuma2008-table1-vacuum", n_cars=1))
    >>> [round(float(f), 4) for f in m.f_hz]
    [0.6924, 0.8571]
    """
    check_params(params)
    A, _ = first_order(assemble(params, without=without))
    eigs = eigensystem(A)
    warning = resolution_warning(speed_model(params, without=without), params.U, eigs)
    return Modes(eigenvalues=_pair_representatives(eigs), warning=warning)


# ---- loci versus a parameter ------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class EigenLoci(_EigenvalueViews):
    """Eigenvalues of the train followed along one parameter.

    Attributes
    ----------
    parameter : str
        The `TrainParameters` field that varies (``"U"`` for speed loci).
    values : ndarray, shape (n_values,)
        Its values, in the field's SI unit (`unit`).
    eigenvalues : ndarray, shape (n_values, n_modes), complex
        Eigenvalues s (1/s) of x' = A x; column m follows one mode (both
        members of each complex pair are kept, so n_modes = 4 N, or twice
        the coordinates of a bogie train).
    shapes : ndarray, shape (n_values, n_modes, n coordinates), complex
        Mode shapes (y_1, alpha_1, ..., y_N, alpha_N; a bogie train's
        `trainss.model.CoordinateLayout`) in m and rad, scaled so that the
        largest car-end lateral displacement is 1 m.
    unit : str
        SI unit of `values`.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import eigen_loci, preset
    >>> loci = eigen_loci(preset("sakuma2008-table1-air", n_cars=1), np.linspace(0, 100, 3))
    >>> loci.eigenvalues.shape, loci.unit
    ((3, 4), 'm/s')
    >>> bool(loci.stable.all())
    True
    """

    parameter: str
    values: np.ndarray
    eigenvalues: np.ndarray
    shapes: np.ndarray
    unit: str

    @property
    def max_real_part(self) -> np.ndarray:
        """Largest Re(s) at each value, 1/s (the growth rate of the worst mode)."""
        return self.eigenvalues.real.max(axis=1)

    @property
    def stable(self) -> np.ndarray:
        """True where no eigenvalue grows (by the instability tolerance of `onsets`)."""
        return np.asarray(unstable_count(self.eigenvalues)) == 0  # one count per value

    def plot(self, **kwargs: Any):
        """Re(s) and Im(s) versus the parameter, stable regions shaded.

        Parameters
        ----------
        **kwargs
            Keyword arguments of `trainss.plots.plot_eigen_loci` (``ax``); an
            unknown one is a ``TypeError``.

        Returns
        -------
        control.ControlPlot
            ``axes`` (2, 1): Re(s) and Im(s).

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import eigen_loci, preset
        >>> eigen_loci(preset("sakuma2008-table1-air", n_cars=1), [0, 50, 100]).plot().axes.shape
        (2, 1)
        """
        return plot_eigen_loci(self, **kwargs)

    def root_locus(self, **kwargs: Any):
        """The loci in the s-plane, coloured by the parameter.

        Parameters
        ----------
        **kwargs
            Keyword arguments of `trainss.plots.plot_root_locus` (``ax``); an
            unknown one is a ``TypeError``.

        Returns
        -------
        control.ControlPlot
            ``axes`` (1, 1).

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import eigen_loci, preset
        >>> cplt = eigen_loci(preset("sakuma2008-table1-air", n_cars=1), [0, 50, 100]).root_locus()
        >>> type(cplt).__name__
        'ControlPlot'
        """
        return plot_root_locus(self, **kwargs)

    def to_pole_zero_data(self):
        """The loci as a `control.PoleZeroData` for pole-zero plots.

        ``gains`` are the parameter's values (SI) and ``loci`` the tracked
        eigenvalues (n_values, 4N), one column per mode (``sort_loci=False``:
        python-control keeps the columns); ``poles`` are the eigenvalues at the
        first value, where the loci start (as python-control's root locus marks
        the open-loop poles).

        Returns
        -------
        control.PoleZeroData

        Examples
        --------
        >>> from trainss import eigen_loci, preset
        >>> data = eigen_loci(preset("sakuma2008-table2", n_cars=1), parameter="c_f",
        ...                   values=[0.0, 5e4, 1e5]).to_pole_zero_data()
        >>> data.loci.shape, data.sysname
        ((3, 4), 'c_f = 0 .. 100000 N s/m')
        """
        import control

        return control.PoleZeroData(poles=self.eigenvalues[0], zeros=np.array([], dtype=complex),
                                    gains=self.values, loci=self.eigenvalues, sort_loci=False,
                                    sysname=f"{self.parameter} = {self.values[0]:g} .. {self.values[-1]:g} "
                                            f"{self.unit}")

    def to_xarray(self):
        """The loci as an `xarray.Dataset` (real and imaginary apart).

        Examples
        --------
        >>> from trainss import eigen_loci, preset
        >>> ds = eigen_loci(preset("sakuma2008-table1-air", n_cars=1), [0, 50]).to_xarray()
        >>> sorted(ds.data_vars)[:2], ds["U"].attrs["units"]
        (['damping_ratio', 'eigenvalue_imag'], 'm/s')
        """
        import xarray as xr

        dims = (self.parameter, "mode")
        coords = {self.parameter: (self.parameter, self.values, {"units": self.unit}),
                  "mode": np.arange(self.eigenvalues.shape[1])}
        return xr.Dataset(
            {"eigenvalue_real": (dims, self.eigenvalues.real, {"units": "1/s"}),
             "eigenvalue_imag": (dims, self.eigenvalues.imag, {"units": "rad/s"}),
             "f_hz": (dims, self.f_hz, {"units": "Hz"}),
             "damping_ratio": (dims, self.damping_ratio, {"units": "1"})},
            coords=coords)


def _normalised_shapes(q: np.ndarray, params: TrainParameters) -> np.ndarray:
    """Scale mode shapes (columns of q, one row per coordinate) to a unit largest car-end displacement.

    The largest end displacement |y_j -+ l*_j alpha_j| (of the body line through the centres of
    gravity) becomes 1 m, real and positive.
    """
    layout = coordinate_layout(params)
    half_lengths = params.per_car("car_length") / 2
    y, alpha = q[layout.y], q[layout.alpha]
    ends = np.concatenate([y - half_lengths[:, None] * alpha, y + half_lengths[:, None] * alpha])
    big = np.argmax(np.abs(ends), axis=0)
    ref = ends[big, np.arange(q.shape[1])]
    ref = np.where(np.abs(ref) > 0, ref, 1.0)
    return q / ref


def _mac_vectors(vecs: np.ndarray, eigs: np.ndarray) -> np.ndarray:
    """State eigenvectors (q, s q) rescaled to (q, s q/|s|), unit length.

    With the velocity part divided by |s| the two members of a lightly damped
    complex pair are nearly orthogonal (their inner product is 2|cos(arg s)|
    times that of the shapes), so the MAC tells them apart.
    """
    n = vecs.shape[0] // 2
    mag = np.abs(eigs)
    scaled = np.concatenate([vecs[:n], vecs[n:] / np.where(mag > 0, mag, 1.0)], axis=0)
    return scaled / np.linalg.norm(scaled, axis=0)


def _settle_exceptional_pairs(before: np.ndarray, after: np.ndarray, vectors: np.ndarray) -> None:
    """Label a complex pair that reaches (or leaves) the real axis by one convention, in place.

    Where a conjugate pair meets on the real axis and splits into two real
    eigenvalues, both real roots leave one point with one eigenvector, so no
    similarity tells the pair's members apart: by conjugate symmetry the MAC and
    the distances of the two assignments are equal, and round-off would choose.
    The convention: the member with Im s > 0 is the larger real eigenvalue on the
    other side. (Eigenvalues of a real matrix are exactly real or exactly
    conjugate, so the tests below are exact.)
    """
    for complex_side, real_side in ((before, after), (after, before)):
        for upper in np.flatnonzero(complex_side.imag > 0):
            lower = np.flatnonzero(complex_side == complex_side[upper].conjugate())
            if lower.size != 1 or real_side[upper].imag != 0 or real_side[lower[0]].imag != 0:
                continue
            if real_side[upper].real < real_side[lower[0]].real:
                pair = [upper, lower[0]]
                after[pair], vectors[:, pair] = after[pair[::-1]], vectors[:, pair[::-1]]


def _track(eigs: list[np.ndarray], vecs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Order eigenvalues along the sequence so that each column is one mode.

    Consecutive steps are matched by an optimal assignment on
    (1 - MAC) + (distance to the linearly predicted eigenvalue)/(spectral size);
    a complex pair reaching the real axis follows `_settle_exceptional_pairs`.
    """
    count = len(eigs)
    out_e = np.empty((count, eigs[0].size), dtype=complex)
    out_v = np.empty((count,) + vecs[0].shape, dtype=complex)
    out_e[0], out_v[0] = eigs[0], vecs[0]
    for i in range(1, count):
        prev_e, prev_v = out_e[i - 1], out_v[i - 1]
        predicted = 2 * prev_e - out_e[i - 2] if i >= 2 else prev_e
        a = _mac_vectors(prev_v, prev_e)
        b = _mac_vectors(vecs[i], eigs[i])
        mac = np.abs(a.conj().T @ b) ** 2
        size = max(1.0, float(np.max(np.abs(eigs[i]))))
        distance = np.abs(predicted[:, None] - eigs[i][None, :]) / size
        rows, cols = scipy.optimize.linear_sum_assignment((1.0 - mac) + distance)
        order = cols[np.argsort(rows)]
        out_e[i], out_v[i] = eigs[i][order], vecs[i][:, order]
        _settle_exceptional_pairs(out_e[i - 1], out_e[i], out_v[i])
    return out_e, out_v


@one_blas_thread
def eigen_loci(params: TrainParameters, speeds: Any = None, *, parameter: str = "U",
               values: Any = None, without: Iterable[str] | str = ()) -> EigenLoci:
    """Eigenvalues followed along a speed or parameter range.

    Parameters
    ----------
    params : TrainParameters
        The train; the swept field is replaced by each value in turn.
    speeds : array_like, optional
        Speeds U in m/s (for ``parameter="U"``; same as ``values``).
    parameter : str
        Any scalar `TrainParameters` field except ``n_cars`` (which changes the
        number of modes).
    values : array_like, optional
        Values of ``parameter`` in its SI unit, strictly monotonic.
    without : iterable of str
        Term groups to switch off (see `trainss.model`).

    Returns
    -------
    EigenLoci

    Examples
    --------
    >>> from trainss import eigen_loci, preset
    >>> loci = eigen_loci(preset("sakuma2008-table1-vacuum", n_cars=1),
    ...                   parameter="beta", values=[0.2, 0.5, 0.8])
    >>> loci.f_hz.round(3)[:, 2].tolist()  # the yaw mode stays in its column
    [0.238, 0.595, 0.952]
    """
    check_params(params)
    parameter_field("parameter", parameter, params.field_names())
    if parameter == "n_cars":
        raise InputError("parameter = 'n_cars' changes the number of modes; compute one locus per N")
    if speeds is not None and values is not None:
        raise InputError("give speeds or values, not both")
    if speeds is not None and parameter != "U":
        raise InputError(f"speeds are for parameter = 'U', not {parameter!r}; use values=")
    given = speeds if speeds is not None else values
    if given is None:
        raise InputError(f"give the values of {parameter!r} (speeds= or values=)")
    grid = monotonic_grid(parameter if speeds is None else "speeds", given)
    resolve_terms(without)
    ndof = coordinate_layout(params).ndof
    require_memory(f"eigenvalue loci of a {params.n_cars}-car train at {grid.size} values",
                   locus_bytes(2 * ndof, grid.size))
    points = [params.replace(**{parameter: float(v)}) for v in grid]  # validates every value

    if parameter == "U":
        family = speed_model(params, without=without)
        matrices = [family.state_matrix(v) for v in grid]
    else:
        matrices = [first_order(assemble(p, without=without))[0] for p in points]
    solved = [eigensystem(A, vectors=True) for A in matrices]
    eigs, vecs = _track([s[0] for s in solved], [s[1] for s in solved])
    shapes = np.stack([_normalised_shapes(v[:ndof], params).T for v in vecs])
    return EigenLoci(parameter=parameter, values=grid, eigenvalues=eigs, shapes=shapes,
                     unit=params.unit(parameter))


# ---- onsets of instability --------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Onset:
    """One loss of stability of the finite train.

    The onset result of `onsets` and `first_onset` (and of a stability map's
    columns). The infinite train's onset at one wavenumber is
    `trainss.WaveOnset`, with the same ``type``, ``U_mps`` and ``f_hz``.

    Attributes
    ----------
    type : str
        ``"flutter"`` (a complex pair crosses into the right half-plane),
        ``"divergence"`` (a real eigenvalue crosses zero) or ``"unstable"``
        (the train is already unstable at the first speed of the range:
        ``U_mps`` is that speed and the mode is the fastest-growing one).
    U_mps : float
        Critical speed, m/s (located to 1e-6 relative).
    f_hz : float
        Frequency of the critical mode, Hz (0 for divergence).
    eigenvalue : complex
        The critical eigenvalue just past the onset, 1/s (for ``"unstable"``,
        the fastest-growing eigenvalue at ``U_mps``).
    shape : ndarray, shape (2 N,), complex
        Critical mode shape (y_1, alpha_1, ..., y_N, alpha_N; a bogie train's
        coordinates, `trainss.model.CoordinateLayout`), m and rad, scaled so
        that the largest car-end lateral displacement is 1 m.
    energy_per_cycle : dict of str to float
        Energy (J) fed into the critical mode by each term group of
        `trainss.model.TERM_GROUPS` and by the mechanical supports and
        couplers (``"structure"``). For flutter it is the work per cycle of
        the group's forces on the neutral oscillation of that shape; for
        divergence, the work -q^T K_g q / 2 of its static forces on the
        buckling shape. The values add up to zero at the onset (the stability
        boundary is where the energy fed equals the energy dissipated); for
        ``"unstable"`` they add up to the (positive) net energy fed into the
        growing mode.

    Examples
    --------
    >>> from trainss import onsets, preset
    >>> onset = onsets(preset("sakuma2008-table1-air", n_cars=1), [300, 400],
    ...                without="end_terms")[0]
    >>> onset.type, round(onset.U_mps, 2), onset.f_hz
    ('divergence', 355.18, 0.0)
    """

    type: str
    U_mps: float
    f_hz: float
    eigenvalue: complex
    shape: np.ndarray
    energy_per_cycle: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready summary: type, U_mps, f_hz.

        Examples
        --------
        >>> from trainss.stability import Onset
        >>> Onset("flutter", 200.0, 0.7, 1j, None).to_dict()
        {'type': 'flutter', 'U_mps': 200.0, 'f_hz': 0.7}
        """
        return {"type": self.type, "U_mps": float(self.U_mps), "f_hz": float(self.f_hz)}


_COEFFICIENTS = ("M", "C0", "C1", "K0", "K1", "K2")


class _GroupMatrices:
    """The speed-polynomial coefficients of each term group (and of the structure).

    A group's coefficients are those of the train minus those of the train
    without the group, both exact speed polynomials, so the energy at any
    speed costs a few quadratic forms and no assembly.
    """

    def __init__(self, params: TrainParameters, without: Iterable[str] | str, sparse: bool = False):
        dropped = resolve_terms(without)
        full = speed_model(params, without=tuple(dropped), sparse=sparse)
        self.groups = {}
        for group in TERM_GROUPS:
            if group not in dropped:
                rest = speed_model(params, without=tuple(dropped | {group}), sparse=sparse)
                self.groups[group] = {name: getattr(full, name) - getattr(rest, name) for name in _COEFFICIENTS}
        structure = speed_model(params, without=TERM_GROUPS, sparse=sparse)
        self.groups["structure"] = {name: getattr(structure, name) for name in _COEFFICIENTS}

    def work_per_cycle(self, U: float, shape: np.ndarray, omega: float) -> dict[str, float]:
        """Energy (J) each group feeds per cycle into a mode ``shape`` at ``U`` and ``omega``."""
        energies = {}
        for group, X in self.groups.items():
            form = {name: complex(shape.conj() @ (X[name] @ shape)) for name in _COEFFICIENTS}
            K = form["K0"] + U * form["K1"] + U * U * form["K2"]
            if omega > 0:
                # work of f_g = -(M_g q'' + C_g q' + K_g q) on q = Re(shape e^{i omega t}) over 2 pi/omega
                C = form["C0"] + U * form["C1"]
                energies[group] = float(-math.pi * (K - omega**2 * form["M"] + 1j * omega * C).imag)
            else:
                energies[group] = float(-0.5 * K.real)
        return energies


def _energy_per_cycle(params: TrainParameters, without: Iterable[str] | str, shape: np.ndarray,
                      omega: float) -> dict[str, float]:
    """Energy per cycle of each term group on a mode of ``shape`` at ``params.U``."""
    return _GroupMatrices(params, without).work_per_cycle(params.U, shape, omega)


@one_blas_thread
def onsets(params: TrainParameters, speed_range: Any, *,
           without: Iterable[str] | str = ()) -> tuple[Onset, ...]:
    """Every loss of stability of the finite train in a speed range.

    The eigenvalues are computed on the grid ``speed_range``; in each interval
    where the number of unstable eigenvalues grows, the crossings of the
    imaginary axis are located by Newton's method on the crossing condition
    (flutter: P(i omega, U) v = 0; divergence: K(U) v = 0), started from the
    modes unstable at the interval's upper speed, to 1e-6 relative or better;
    where Newton does not account for the whole rise, the interval is bisected.
    A complex pair entering the right half-plane is flutter, a real eigenvalue
    crossing zero is divergence. An interval in which one mode restabilises
    while another destabilises is not resolved: refine the grid to see such
    events. A train already unstable at the first speed gives a first onset of
    type ``"unstable"`` at that speed (its fastest-growing mode); later onsets
    are the further losses. An eigenvalue counts as unstable when its real
    part exceeds 1e-11 max(1, max|s|) (1/s), far above the eigen-solve's
    round-off, and it is not numerically zero (|s| > 1.5e-8 max(1, max|s|):
    the double zeros of a train without supports at rest are marginal).
    Such a train, with rigid-body modes (a singular stiffness) at the first
    speed U0, that is unstable just above it diverges from U0 on: its first
    onset is a ``"divergence"`` at U0 exactly (the crossings found within the
    rounding of det K near U0 are U0 itself), as in `first_onset` and
    `trainss.stability_map`. When the eigen-solve cannot resolve the real
    parts the decisions need (eps ||A||_1 above the tolerance at the range's
    first or last speed, e.g. a field of 1e30), a `RuntimeWarning` says so
    and names the fields that cause it (`first_onset`: trains up to 250 cars).

    Parameters
    ----------
    params : TrainParameters
        The train; its ``U`` is ignored.
    speed_range : array_like
        Strictly monotonic speeds, m/s (at least two, >= 0).
    without : iterable of str
        Term groups to switch off (see `trainss.model`).

    Returns
    -------
    tuple of Onset
        In ascending speed.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import onsets, preset
    >>> found = onsets(preset("sakuma2008-table1-air"), np.arange(0, 300, 10.0))
    >>> [(o.type, round(o.U_mps, 1), round(o.f_hz, 3)) for o in found]
    [('flutter', 223.9, 0.726), ('flutter', 223.9, 0.735), ('flutter', 241.5, 0.708)]
    >>> onsets(preset("sakuma2008-table1-air"), [250.0, 300.0])[0].type
    'unstable'
    """
    check_params(params)
    speeds = speed_scan("speed_range", speed_range)
    resolve_terms(without)
    model = speed_model(params, without=without)
    _warn_unresolved(model, speeds)
    found = losses(model, speeds)
    if not found:
        return ()
    groups = _GroupMatrices(params, model.without)
    return tuple(_onset(params, groups, loss) for loss in found)


# The resolution of the eigen-solve is checked (one dense solve per end of the range) up to
# this many states: the whole train's A at the speeds where ||A|| is largest and smallest.
_RESOLUTION_CHECK_MAX_STATES = 1000


def _warn_unresolved(model, speeds: np.ndarray) -> None:
    """A RuntimeWarning when the eigen-solve cannot decide stability at the range's ends."""
    for U in (float(speeds[0]), float(speeds[-1])):
        warning = resolution_warning(model, U)
        if warning:
            warnings.warn(warning, RuntimeWarning, stacklevel=3)
            return


def _onset(params: TrainParameters, groups: _GroupMatrices, loss) -> Onset:
    """The `Onset` of a located loss of stability: its normalised shape and energies."""
    shape = _normalised_shapes(loss.shape[:, None], params)[:, 0]
    return Onset(type=loss.kind, U_mps=float(loss.U), f_hz=loss.omega / (2 * np.pi), eigenvalue=loss.eigenvalue,
                 shape=shape, energy_per_cycle=groups.work_per_cycle(float(loss.U), shape, loss.omega))


@one_blas_thread
def first_onset(params: TrainParameters, speed_range: Any, *,
                without: Iterable[str] | str = ()) -> Onset | None:
    """The first loss of stability in a speed range, any train length.

    Short trains (4N <= 200 states), trains whose cars differ and bogie trains
    (`trainss.BogieTrainParameters`, any length): the grid is scanned with
    dense spectra, lowest speed first, and the crossing located
    by Newton's method (the first onset of `onsets`). Longer trains of
    identical cars: banded solves only. At each grid speed the eigenvalues
    near the modes where an instability is predicted are found by shift-invert
    Arnoldi (`trainss.solvers.eigenvalues_near`): the rightmost modes of a
    40-car train and those nearest s = 0 (a divergence is preceded by a mode
    whose frequency falls to zero), and the infinite train's rightmost Bloch
    waves. The first grid speed where one grows brackets the onset, which
    Newton's method locates on the banded crossing condition. Up to 1000
    states (250 cars) the result is checked by dense spectra at the grid
    speeds around it (and the grid scanned densely where they disagree).
    Beyond that an instability of a mode none of those predictions is near
    would go unseen: the route rests on a long train's critical modes being
    its end-car modes, which a 40-car train already has, or its band modes,
    which the Bloch waves give (docs/performance.md).

    Parameters
    ----------
    params : TrainParameters
        The train; its ``U`` is ignored.
    speed_range : array_like
        Strictly monotonic speeds, m/s (at least two, >= 0).
    without : iterable of str
        Term groups to switch off (see `trainss.model`).

    Returns
    -------
    Onset or None
        The first onset, of type ``"unstable"`` when the train is unstable at
        the first speed; None when it is stable at every speed of the range.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import first_onset, preset
    >>> onset = first_onset(preset("sakuma2008-table1-air", n_cars=300), np.arange(300.0, 401.0, 10.0))
    >>> onset.type, round(onset.U_mps, 2)
    ('divergence', 355.18)
    >>> first_onset(preset("sakuma2008-table1-vacuum"), [0.0, 100.0]) is None
    True
    """
    check_params(params)
    speeds = speed_scan("speed_range", speed_range)
    dropped = tuple(sorted(resolve_terms(without)))
    if 4 * params.n_cars <= _RESOLUTION_CHECK_MAX_STATES:
        _warn_unresolved(speed_model(params, without=dropped), speeds)
    loss = first_loss(params, speeds, dropped)
    if loss is None:
        return None
    return _onset(params, _GroupMatrices(params, dropped, sparse=2 * coordinate_layout(params).ndof > 200), loss)
