"""The random buffeting field: a stationary Gaussian force per unit length convected from head to tail.

`BuffetingForce` holds the field's spectrum (the default log-normal band around
f_E = St U / (2 a), or a user table scaled by Strouhal similarity, one for the
whole train or one per car), its coherence (``"frozen"`` or ``"corcos"``), an
intensity profile along the train, a concentrated random wake load on the tail
car, and the checks that keep it within double range at a train;
`default_positions` are the floor points where the response is reported, and
`floor_points` checks a user's. docs/excitation.md gives the sources.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arguments import check_params
from .._checks import increasing_grid, nonnegative_values, real_scalar
from .._limits import MAX_PHASE
from ..errors import InputError, InputTypeError
from ..forcing import DEFAULT_SPEED_RATIO, DEFAULT_STROUHAL
from ..parameters import LARGEST_MAGNITUDE, TrainParameters
from .forces import corcos_csd, force_csd

__all__ = ["BuffetingForce", "COHERENCES", "default_positions"]

COHERENCES = ("frozen", "corcos")

DEFAULT_LOG_WIDTH = 0.25
"""s of the log-normal band: about +-25 % around f_E holds 68 % of the variance (ours)."""

LOG_WIDTH_RANGE = (1e-6, 4.0)
"""Allowed s: narrower bands are the paper's sinusoid to 1e-6 (and their grid step s/8 leaves
double precision); at s = 4 the band f_E exp(+-8 s) already spans 28 decades either side."""

LOGNORMAL_SPAN = 8.0
"""The log-normal band is integrated over f_E exp(+-8 s): the rest holds 1e-15 of the variance."""

WAKE_STROUHAL = 0.2
"""Strouhal number f_W H / U of a high-speed train's near-wake periodicity on the train's height H
(Bell, Burton, Thompson, Herbst & Sheridan, J. Fluids Struct. 61, 2016; docs/excitation.md)."""


def _lognormal(f: np.ndarray, centre: float, width: float, variance: float) -> np.ndarray:
    """variance exp(-ln^2(f/centre) / (2 width^2)) / (f width sqrt(2 pi)), 0 at f = 0."""
    safe = np.where(f > 0, f, 1.0)
    density = np.exp(-np.log(safe / centre) ** 2 / (2 * width * width)) / (safe * width * math.sqrt(2 * math.pi))
    return np.where(f > 0, variance * density, 0.0)


def default_positions(params: TrainParameters) -> dict[str, np.ndarray]:
    """Floor points zeta (m): front support, centre, rear support.

    zeta = -beta l*, 0, +beta l* of each car (l* its half-length).

    Parameters
    ----------
    params : TrainParameters
        The train.

    Returns
    -------
    dict
        ``{"front": ..., "centre": ..., "rear": ...}``, arrays of shape (N,).

    Examples
    --------
    >>> from trainss import default_positions, preset
    >>> {k: float(v[0]) for k, v in default_positions(preset("sakuma2008-table2")).items()}
    {'front': -9.0, 'centre': 0.0, 'rear': 9.0}
    """
    check_params(params)
    half = params.per_car("car_length") / 2
    return {"front": -params.beta * half, "centre": np.zeros_like(half), "rear": params.beta * half}


def floor_points(params: TrainParameters, positions: Mapping[str, Any] | None) -> tuple[tuple, np.ndarray]:
    """Names and zeta (m, (n_positions, N)) of the floor points, each checked to lie on its car.

    ``positions`` is name -> zeta from the car centre (one value for every car, or one per
    car); None gives `default_positions`. Package-internal: the check of the responses'
    ``positions=``.
    """
    if positions is None:
        positions = default_positions(params)
    if not isinstance(positions, Mapping) or not positions:
        raise InputTypeError(f"positions = {positions!r} is not a non-empty mapping of name -> zeta (m)")
    half = params.per_car("car_length") / 2
    names, values = [], []
    for name, value in positions.items():
        zeta = np.broadcast_to(np.asarray(value, dtype=float), half.shape)
        outside = ~np.isfinite(zeta) | (np.abs(zeta) > half * (1 + 1e-12))
        if np.any(outside):
            j = int(np.argmax(outside))
            raise InputError(f"positions[{name!r}] = {float(zeta[j])!r} m on car {j + 1} is outside the car; "
                             f"allowed range [-{half[j]:g}, {half[j]:g}] m (zeta from the centre)")
        names.append(str(name))
        values.append(zeta)
    return tuple(names), np.array(values)


@dataclass(frozen=True)
class BuffetingForce:
    """A random lateral force field convected from head to tail.

    A stationary Gaussian field of force per unit length (N/m), convected at
    V_E = ``speed_ratio`` U, with a one-sided PSD S(f) in (N/m)^2/Hz: the
    log-normal band around f_E = ``strouhal`` U / (2a) with log-width
    ``log_width`` and variance F_E^2 / 2, F_E = ``C_E`` rho_f a U^2 / 2 (the
    default), or a table (``table_f_hz``, ``table_psd``), linear between its
    points and zero outside them, measured at the train speed
    ``table_speed_mps`` and scaled to others by Strouhal similarity
    (S_U(f) = (U/U0)^3 S_U0(f U0/U)); without ``table_speed_mps`` the table
    holds at every speed. A table with one row per car gives each car its
    own spectrum S_j (the reference S is their mean; `from_car_forces`
    makes one from measured car side forces).

    Along the train, ``intensity`` (one factor I_j >= 0 per car) scales the
    field on car j: cross-spectra I_i I_j S (1 everywhere is the uniform
    field). A wake load (``wake_C_W`` > 0) adds a concentrated random lateral
    force F_W on the tail car, independent of the field, acting
    ``wake_arm_m`` behind its centre (default its rear end): a log-normal
    band of log-width ``wake_log_width`` around f_W = ``wake_strouhal`` U / H
    (H = ``wake_height_m``, default 2a) with RMS C_W rho_f U^2 pi a^2 / 2.

    Parameters
    ----------
    speed_ratio : float
        V_E / U (> 0).
    strouhal : float
        St = 2 a f_E / U (> 0).
    log_width : float
        s, the standard deviation of ln f in the band (> 0).
    C_E : float
        Force coefficient (>= 0).
    table_f_hz : sequence of float, optional
        Increasing frequencies of a tabulated spectrum, Hz (> 0; at least 2).
    table_psd : sequence of float, or sequence of sequences, optional
        S at ``table_f_hz``, (N/m)^2/Hz (>= 0, finite): one row for the
        whole train, or one row per car (N rows, head first).
    table_speed_mps : float, optional
        Train speed (m/s) at which the table holds.
    coherence : {"frozen", "corcos"}
        Fully coherent convected field, or Corcos-type decay
        exp(-2 pi f |dx| / (kappa V_E)) of the coherence with separation dx.
    kappa : float, optional
        Decay parameter of the Corcos coherence (> 0; ``inf`` is frozen).
    intensity : sequence of float, optional
        Amplitude factor I_j >= 0 of the field on each car, head first
        (default 1 on every car).
    wake_C_W : float
        RMS lateral force coefficient of the wake load on the tail car, on
        rho_f U^2 pi a^2 / 2 (>= 0; 0: no wake load).
    wake_strouhal : float
        St_W = f_W H / U of the wake load's band (> 0; default 0.2).
    wake_height_m : float, optional
        The length H of St_W, m (> 0; default 2a, the model train's diameter).
    wake_log_width : float
        Log-width of the wake load's band (as ``log_width``).
    wake_arm_m : float, optional
        zeta of the wake load's point on the tail car, m from its centre,
        positive toward the tail (|zeta| <= l*; default +l*, the rear end).

    Examples
    --------
    >>> from trainss import BuffetingForce, preset
    >>> p = preset("sakuma2008-table2")
    >>> force = BuffetingForce()
    >>> round(force.centre_frequency(p), 4), round(force.convection_speed(p), 2)
    (2.8898, 81.84)
    >>> round(force.variance(p) ** 0.5, 1)            # F_E / sqrt(2), N/m
    483.3
    >>> wake = BuffetingForce(wake_C_W=0.05)
    >>> round(wake.wake_frequency(p), 2), round(wake.wake_variance(p) ** 0.5, 1)   # Hz, N
    (5.78, 3167.3)
    """

    speed_ratio: float = DEFAULT_SPEED_RATIO
    strouhal: float = DEFAULT_STROUHAL
    log_width: float = DEFAULT_LOG_WIDTH
    C_E: float = 0.06
    table_f_hz: tuple[float, ...] | None = None
    table_psd: tuple[float, ...] | tuple[tuple[float, ...], ...] | None = None
    table_speed_mps: float | None = None
    coherence: str = "frozen"
    kappa: float | None = None
    intensity: tuple[float, ...] | None = None
    wake_C_W: float = 0.0
    wake_strouhal: float = WAKE_STROUHAL
    wake_height_m: float | None = None
    wake_log_width: float = DEFAULT_LOG_WIDTH
    wake_arm_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("speed_ratio", "strouhal"):
            object.__setattr__(self, name, real_scalar(name, getattr(self, name), low=0.0, low_open=True))
        object.__setattr__(self, "log_width", real_scalar("log_width", self.log_width, low=LOG_WIDTH_RANGE[0],
                                                          high=LOG_WIDTH_RANGE[1]))
        object.__setattr__(self, "C_E", real_scalar("C_E", self.C_E, low=0.0))
        if self.coherence not in COHERENCES:
            raise InputError(f"coherence = {self.coherence!r} is not valid; choose from {COHERENCES}")
        if self.coherence == "corcos":
            if self.kappa is None:
                raise InputError("coherence = 'corcos' needs kappa (> 0, the coherence decay parameter)")
            object.__setattr__(self, "kappa", real_scalar("kappa", self.kappa, low=0.0, low_open=True,
                                                          allow_inf=True))
        elif self.kappa is not None:
            raise InputError(f"kappa = {self.kappa!r} is for coherence = 'corcos'; "
                             f"coherence = {self.coherence!r} takes none")
        if (self.table_f_hz is None) != (self.table_psd is None):
            raise InputError("give both table_f_hz and table_psd (a tabulated spectrum), or neither")
        if self.table_f_hz is not None:
            f = increasing_grid("table_f_hz", self.table_f_hz, low=0.0, low_open=True, unit="Hz", min_size=2)
            s = nonnegative_values("table_psd", self.table_psd, unit="(N/m)^2/Hz")
            if s.shape[-1:] != f.shape or s.ndim > 2 or s.size == 0:
                raise InputError(f"table_psd has shape {s.shape}; expected ({f.size},) like table_f_hz, or "
                                 f"(n_cars, {f.size}): one row per car")
            if not np.any(s > 0):
                raise InputError("table_psd is zero everywhere; allowed: values >= 0, not all 0")
            object.__setattr__(self, "table_f_hz", tuple(float(v) for v in f))
            object.__setattr__(self, "table_psd", tuple(float(v) for v in s) if s.ndim == 1
                               else tuple(tuple(float(v) for v in row) for row in s))
            if self.table_speed_mps is not None:
                object.__setattr__(self, "table_speed_mps", real_scalar(
                    "table_speed_mps", self.table_speed_mps, low=0.0, low_open=True, unit="m/s"))
        elif self.table_speed_mps is not None:
            raise InputError("table_speed_mps is for a tabulated spectrum (table_f_hz, table_psd)")
        if self.intensity is not None:
            factors = nonnegative_values("intensity", self.intensity)
            if factors.ndim != 1 or factors.size == 0:
                raise InputError(f"intensity has shape {factors.shape}; give one factor per car (a 1-D sequence)")
            object.__setattr__(self, "intensity", tuple(float(v) for v in factors))
        object.__setattr__(self, "wake_C_W", real_scalar("wake_C_W", self.wake_C_W, low=0.0))
        object.__setattr__(self, "wake_strouhal", real_scalar("wake_strouhal", self.wake_strouhal, low=0.0,
                                                              low_open=True))
        object.__setattr__(self, "wake_log_width", real_scalar("wake_log_width", self.wake_log_width,
                                                               low=LOG_WIDTH_RANGE[0], high=LOG_WIDTH_RANGE[1]))
        if self.wake_height_m is not None:
            object.__setattr__(self, "wake_height_m", real_scalar("wake_height_m", self.wake_height_m, low=0.0,
                                                                  low_open=True, unit="m"))
        if self.wake_arm_m is not None:
            object.__setattr__(self, "wake_arm_m", real_scalar("wake_arm_m", self.wake_arm_m, unit="m"))

    @classmethod
    def from_car_forces(cls, params: TrainParameters, f_hz: Any, car_psd: Any, *,
                        neighbour_coherence: Any = None, **fields: Any) -> BuffetingForce:
        """The field whose cars feel measured side-force spectra.

        Car j's side force Fy_j = int F dx over the car has the PSD
        G_j = S_j K_jj, K_jj the lateral entry of `force_csd` for a unit
        spectrum (for the frozen field (2 sin(k l*) / k)^2, k = 2 pi f / V_E),
        so each car's per-metre spectrum is S_j = G_j / K_jj: a table with
        one row per car, measured at the train's speed. Where K_jj is below
        1e-3 (2 l*)^2 (the car holds whole wavelengths and its side force
        says nothing about S) S_j is interpolated from the other frequencies.
        With ``neighbour_coherence`` (the measured coherence of each pair of
        neighbouring cars' side forces) the field is a Corcos one whose kappa
        fits it best (least squares on the squared coherence, weighted by the
        measured spectra).

        Parameters
        ----------
        params : TrainParameters
            The train at the speed U of the measurement.
        f_hz : array_like, shape (n_f,)
            Increasing frequencies, Hz (> 0; at least 2).
        car_psd : array_like, shape (N, n_f)
            Measured one-sided PSD of each car's side force, N^2/Hz (>= 0).
        neighbour_coherence : array_like, shape (N - 1, n_f), optional
            Squared coherence of cars j and j + 1's side forces, in [0, 1].
        **fields
            Other fields of the result (``speed_ratio``, ``coherence``,
            ``kappa``, the wake load...); not the table's.

        Returns
        -------
        BuffetingForce

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import BuffetingForce, force_csd, preset
        >>> p = preset("sakuma2008-table2", n_cars=2)
        >>> f = np.linspace(0.5, 2.5, 9)
        >>> measured = force_csd(p, BuffetingForce(table_f_hz=f, table_psd=np.full(9, 30.0)), f)
        >>> car_psd = np.stack([measured[:, 0, 0].real, measured[:, 2, 2].real])
        >>> np.round(BuffetingForce.from_car_forces(p, f, car_psd).table_psd, 6).tolist()[0][:3]
        [30.0, 30.0, 30.0]
        """
        check_params(params)
        taken = {"table_f_hz", "table_psd", "table_speed_mps"} & set(fields)
        if taken:
            raise InputError(f"{sorted(taken)} come from the measurement; give the other fields only")
        f = increasing_grid("f_hz", f_hz, low=0.0, low_open=True, unit="Hz", min_size=2)
        n = params.n_cars
        measured = nonnegative_values("car_psd", car_psd, shape=(n, f.size), unit="N^2/Hz")
        if neighbour_coherence is not None:
            if n < 2:
                raise InputError("neighbour_coherence needs at least 2 cars")
            gamma = nonnegative_values("neighbour_coherence", neighbour_coherence, shape=(n - 1, f.size))
            if np.any(gamma > 1):
                raise InputError("neighbour_coherence holds a value above 1; allowed range [0, 1] (squared coherence)")
            fields = dict(fields, coherence="corcos", kappa=cls._fitted_kappa(params, f, measured, gamma, fields))
        grid = tuple(f.tolist())
        unit = cls(table_f_hz=grid, table_psd=(1.0,) * f.size, **fields)
        kernel = np.diagonal(force_csd(params, unit, f), axis1=1, axis2=2)[:, 0::2].real.T       # K_jj, (N, n_f)
        full = (params.per_car("car_length")[:, None]) ** 2
        usable = kernel >= 1e-3 * full
        if np.any(usable.sum(axis=1) < 2):
            j = int(np.argmin(usable.sum(axis=1)))
            raise InputError(f"car {j + 1}'s side force carries the field at fewer than 2 of the frequencies (the car "
                             "holds whole wavelengths V_E / f at the others); measure more frequencies")
        rows = [np.interp(f, f[ok], g[ok] / k[ok]) for g, k, ok in zip(measured, kernel, usable)]
        return cls(table_f_hz=grid, table_psd=tuple(tuple(row.tolist()) for row in rows),
                   table_speed_mps=float(params.U), **fields)

    @staticmethod
    def _fitted_kappa(params: TrainParameters, f: np.ndarray, measured: np.ndarray, gamma: np.ndarray,
                      fields: dict) -> float:
        """Corcos kappa whose neighbour coherence of car side forces fits the measured one best."""
        import scipy.optimize

        probe = BuffetingForce(**{k: v for k, v in fields.items() if k in ("speed_ratio",)})
        speed = probe.convection_speed(params)
        weight = np.sqrt(measured[:-1] * measured[1:])

        def misfit(log_kappa: float) -> float:
            decay = 2 * np.pi * f / (math.exp(log_kappa) * speed)
            csd = corcos_csd(params, f, speed, decay)
            lateral = csd[:, 0::2, 0::2]
            diag = np.diagonal(lateral, axis1=1, axis2=2).real
            model = np.abs(np.diagonal(lateral, offset=1, axis1=1, axis2=2)) ** 2 / (diag[:, :-1] * diag[:, 1:])
            return float(np.sum(weight * (model.T - gamma) ** 2))

        best = scipy.optimize.minimize_scalar(misfit, bounds=(math.log(1e-2), math.log(1e3)), method="bounded",
                                              options={"xatol": 1e-6})
        return float(math.exp(best.x))

    @property
    def is_tabulated(self) -> bool:
        """True when the spectrum is the user's table."""
        return self.table_f_hz is not None

    @property
    def is_per_car(self) -> bool:
        """True when the table holds one spectrum per car."""
        return self.table_psd is not None and isinstance(self.table_psd[0], tuple)  # a table has both

    @property
    def has_wake(self) -> bool:
        """True when a wake load acts on the tail car (``wake_C_W`` > 0)."""
        return self.wake_C_W > 0

    @property
    def narrowest_log_width(self) -> float | None:
        """The smallest log-width among the log-normal bands in use (None for a table alone)."""
        widths = ([] if self.is_tabulated else [self.log_width]) + ([self.wake_log_width] if self.has_wake else [])
        return min(widths) if widths else None

    def _table(self) -> np.ndarray:
        """The table's rows, (n_rows, n_f)."""
        return np.atleast_2d(np.asarray(self.table_psd, dtype=float))

    def check(self, params: TrainParameters) -> float:
        """The train's speed U (m/s), once the field at it is checked.

        The convection speed V_E, the band of frequencies and the force
        amplitude F_E (or a table's variance) must lie within
        `trainss.parameters.LARGEST_MAGNITUDE` (1e30) of their units (F_E may also be 0),
        the bound of every train field, so that squares and products of the
        response stay finite; the message gives the field parameter's range at
        this speed. Every other method checks the field this way first.

        Parameters
        ----------
        params : TrainParameters
            The train (its speed U > 0).

        Returns
        -------
        float

        Raises
        ------
        trainss.InputError
            The train stands still, or the field leaves double range at this speed.

        Examples
        --------
        >>> from trainss import BuffetingForce, InputError, preset
        >>> p = preset("sakuma2008-table2")
        >>> BuffetingForce().check(p)
        102.3
        >>> try:
        ...     BuffetingForce(C_E=1e30).check(p)
        ... except InputError as exc:
        ...     print(str(exc)[:58])
        the field's force amplitude F_E = C_E rho_f a U^2 / 2 = 1.
        """
        U = params.U
        if not (U > 0):
            raise InputError(f"the buffeting field needs a moving train; U = {U!r} m/s, "
                             "allowed range (0, inf)")
        U, big, at = float(U), LARGEST_MAGNITUDE, f"at U = {U:g} m/s"
        n = params.n_cars
        if self.intensity is not None and len(self.intensity) != n:
            raise InputError(f"intensity has {len(self.intensity)} factor(s); the train has n_cars = {n}: give one "
                             "per car")
        if self.table_psd is not None and self.is_per_car and len(self.table_psd) != n:
            raise InputError(f"table_psd has {len(self.table_psd)} rows (one spectrum per car); the train has "
                             f"n_cars = {n}")
        if self.has_wake:
            self._check_wake(params, U)
        V_E = self.speed_ratio * U
        if not 1 / big <= V_E <= big:
            raise InputError(f"the field's convection speed V_E = speed_ratio U = {V_E:.3g} m/s {at} is out of range, "
                             f"allowed range [{1 / big:g}, {big:g}] m/s; speed_ratio = {self.speed_ratio!r}, allowed "
                             f"range [{1 / big / U:.3g}, {big / U:.3g}] {at}")
        if self.table_f_hz is not None:
            scale = self._similarity(U)
            low, high = self.table_f_hz[0] * scale, self.table_f_hz[-1] * scale
            if not (1 / big <= low and high <= big):
                raise InputError(f"the table's frequencies scaled to U = {U:g} m/s, {low:.3g}-{high:.3g} Hz, are "
                                 f"out of range, allowed range [{1 / big:g}, {big:g}] Hz; table_speed_mps = "
                                 f"{self.table_speed_mps!r} m/s is too far from U")
            variance = float(np.trapezoid(self._table(), self.table_f_hz).max()) * scale**4 if scale < big**0.25 \
                else math.inf
            if not 1 / (2 * big * big) <= variance <= big * big / 2:
                raise InputError(f"the table's variance scaled to U = {U:g} m/s is {variance:.3g} (N/m)^2, out of "
                                 f"range, allowed range [{1 / (2 * big * big):g}, {big * big / 2:g}] (N/m)^2 (RMS "
                                 f"forces of 1/{big:g} to {big:g} N/m); scale table_psd or give table_speed_mps "
                                 "nearer U")
            self._check_wavelengths(params, U, V_E, high, f"the table's top frequency table_f_hz[-1] = "
                                    f"{self.table_f_hz[-1]!r} Hz (at U = {U:g} m/s: {high:.3g} Hz)")
            return U
        f_E = self.strouhal * U / (2 * params.radius)
        spread = LOGNORMAL_SPAN * self.log_width
        if not (f_E > 0 and math.log(1 / big) <= math.log(f_E) - spread and math.log(f_E) + spread <= math.log(big)):
            factor = 2 * params.radius / U
            raise InputError(f"the field's band f_E exp(+-8 s) with f_E = St U / (2 a) = {f_E:.3g} Hz {at} leaves the "
                             f"range [{1 / big:g}, {big:g}] Hz; strouhal = {self.strouhal!r}, allowed range "
                             f"[{factor * math.exp(spread) / big:.3g}, {factor * big * math.exp(-spread):.3g}] {at} "
                             f"and log_width = {self.log_width!r}")
        # zero (no air, C_E = 0) is a zero field; a nonzero one within [1e-30, 1e30] N/m, or its squares
        # underflow and the comfort ratios become 0 / 0
        pressure = 0.5 * params.rho_f * params.radius * U * U
        amplitude = self.C_E * pressure
        if amplitude != 0 and not 1 / big <= amplitude <= big:
            raise InputError(f"the field's force amplitude F_E = C_E rho_f a U^2 / 2 = {amplitude:.3g} N/m {at} is "
                             f"out of range, allowed 0 or [{1 / big:g}, {big:g}] N/m; {at} rho_f = {params.rho_f!r} "
                             f"kg/m^3 allows C_E in [{1 / big / pressure:.3g}, {big / pressure:.3g}] and "
                             f"C_E = {self.C_E!r} allows rho_f in [{params.rho_f / amplitude / big:.3g}, "
                             f"{params.rho_f / amplitude * big:.3g}] kg/m^3 (or 0)")
        top = f_E * math.exp(spread)
        self._check_wavelengths(params, U, V_E, top, f"the band's top f_E exp(8 s) = {top:.3g} Hz (strouhal = "
                                f"{self.strouhal!r}, log_width = {self.log_width!r}{{width_hint}})",
                                width_bound=(f_E, LOGNORMAL_SPAN))
        return U

    def _check_wavelengths(self, params: TrainParameters, U: float, V_E: float, field_top: float, source: str,
                           width_bound: tuple[float, float] | None = None) -> None:
        """The shortest wavelength V_E / f of the grid's band (the field's and a wake's) against the
        train: its phase k x along the train must keep digits (below `trainss._limits.MAX_PHASE`)."""
        length = float(np.sum(params.per_car("car_length")))
        f_max = V_E * MAX_PHASE / (2 * math.pi * length)
        top, what = field_top, source
        if self.has_wake:
            height = 2 * params.radius if self.wake_height_m is None else self.wake_height_m
            wake_top = self.wake_strouhal * U / height * math.exp(LOGNORMAL_SPAN * self.wake_log_width)
            if wake_top > top and wake_top > f_max:
                top, what, width_bound = wake_top, (
                    f"the wake load's band top f_W exp(8 s_W) = {wake_top:.3g} Hz (wake_strouhal = "
                    f"{self.wake_strouhal!r}, wake_log_width = {self.wake_log_width!r})"), None
        if top <= f_max:
            return
        if width_bound is not None:
            centre, span = width_bound
            widest = math.log(f_max / centre) / span if f_max > centre else 0.0
            what = what.format(width_hint=f"; log_width <= {widest:.3g} keeps it" if widest >= LOG_WIDTH_RANGE[0]
                               else "")
        raise InputError(f"speed_ratio = {self.speed_ratio!r} and {what} at U = {U:g} m/s give wavelengths V_E / f "
                         f"down to {V_E / top:.3g} m: their phase k x along the {length:g} m train passes "
                         f"{MAX_PHASE:g} rad and keeps no digits; allowed at this speed: frequencies up to "
                         f"V_E {MAX_PHASE:g} / (2 pi L) = {f_max:.3g} Hz, or speed_ratio >= "
                         f"{2 * math.pi * length * top / (MAX_PHASE * U):.3g}")

    def _check_wake(self, params: TrainParameters, U: float) -> None:
        """The wake load's band and RMS force within double range, and its point on the tail car."""
        big, at = LARGEST_MAGNITUDE, f"at U = {U:g} m/s"
        half = float(params.per_car("car_length")[-1]) / 2
        if self.wake_arm_m is not None and abs(self.wake_arm_m) > half * (1 + 1e-12):
            raise InputError(f"wake_arm_m = {self.wake_arm_m!r} m is outside the tail car; allowed range "
                             f"[-{half:g}, {half:g}] m (zeta from its centre)")
        height = 2 * params.radius if self.wake_height_m is None else self.wake_height_m
        f_w = self.wake_strouhal * U / height
        spread = LOGNORMAL_SPAN * self.wake_log_width
        if not (f_w > 0 and math.log(1 / big) <= math.log(f_w) - spread and math.log(f_w) + spread <= math.log(big)):
            raise InputError(f"the wake load's band f_W exp(+-8 s_W) with f_W = St_W U / H = {f_w:.3g} Hz {at} leaves "
                             f"the range [{1 / big:g}, {big:g}] Hz; wake_strouhal = {self.wake_strouhal!r}, "
                             f"wake_height_m = {height!r} m, wake_log_width = {self.wake_log_width!r}")
        rms = self.wake_C_W * 0.5 * params.rho_f * U * U * math.pi * params.radius**2
        if rms != 0 and not 1 / big <= rms <= big:
            raise InputError(f"the wake load's RMS force C_W rho_f U^2 pi a^2 / 2 = {rms:.3g} N {at} is out of range, "
                             f"allowed 0 or [{1 / big:g}, {big:g}] N; wake_C_W = {self.wake_C_W!r}")

    def _similarity(self, U: float) -> float:
        """U / U0 of Strouhal similarity at speed U (1 without a table speed)."""
        return 1.0 if self.table_speed_mps is None else U / self.table_speed_mps

    def similarity_scale(self, params: TrainParameters) -> float:
        """U / U0, the table's Strouhal-similarity scale at the train.

        The table measured at U0 = ``table_speed_mps`` holds at U with its
        frequencies times U / U0 and its PSD times (U / U0)^3; without
        ``table_speed_mps`` (and for the log-normal band) the scale is 1.

        Parameters
        ----------
        params : TrainParameters
            The train (its speed U > 0); the field at it is checked first.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> force = BuffetingForce(table_f_hz=[1.0, 3.0], table_psd=[2.0, 2.0], table_speed_mps=51.15)
        >>> force.similarity_scale(preset("sakuma2008-table2"))
        2.0
        """
        return self._similarity(self.check(params))

    def convection_speed(self, params: TrainParameters) -> float:
        """V_E = speed_ratio U, m/s.

        Parameters
        ----------
        params : TrainParameters
            The train (its speed U > 0).

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> BuffetingForce(speed_ratio=0.5).convection_speed(preset("sakuma2008-table2"))
        51.15
        """
        return self.speed_ratio * self.check(params)

    def amplitude(self, params: TrainParameters) -> float:
        """F_E = C_E rho_f a U^2 / 2, N/m (the paper's sinusoid).

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> round(BuffetingForce().amplitude(preset("sakuma2008-table2")), 1)
        683.5
        """
        U = self.check(params)
        return 0.5 * self.C_E * params.rho_f * params.radius * U * U

    def centre_frequency(self, params: TrainParameters) -> float:
        """f_E = St U / (2 a), Hz; a table's peak for a table.

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> round(BuffetingForce(strouhal=0.2).centre_frequency(preset("sakuma2008-table2")), 3)
        5.78
        """
        if self.table_f_hz is not None:
            return float(self.table_f_hz[int(np.argmax(self._table().mean(axis=0)))]) * self.similarity_scale(params)
        return self.strouhal * self.check(params) / (2 * params.radius)

    def variance(self, params: TrainParameters) -> float:
        """int S df, (N/m)^2 (F_E^2 / 2 for the log-normal band).

        For a per-car table, that of the mean of its rows.

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> force = BuffetingForce(table_f_hz=[1.0, 3.0], table_psd=[2.0, 2.0])
        >>> force.variance(preset("sakuma2008-table2"))
        4.0
        """
        if self.is_tabulated:
            scale = self.similarity_scale(params)
            return float(np.trapezoid(self._table().mean(axis=0), self.table_f_hz)) * scale**4
        return 0.5 * self.amplitude(params) ** 2

    def band_hz(self, params: TrainParameters) -> tuple[float, float]:
        """Frequencies (Hz) between which S is integrated.

        f_E exp(-+8 s) for the log-normal band, the table's ends for a table;
        with a wake load, widened to hold its band f_W exp(-+8 s_W) too.

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        tuple of float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> [round(f, 3) for f in BuffetingForce().band_hz(preset("sakuma2008-table2"))]
        [0.391, 21.353]
        """
        if self.table_f_hz is not None:
            scale = self.similarity_scale(params)
            lo, hi = self.table_f_hz[0] * scale, self.table_f_hz[-1] * scale
        else:
            f_e = self.centre_frequency(params)
            lo, hi = f_e * math.exp(-LOGNORMAL_SPAN * self.log_width), f_e * math.exp(LOGNORMAL_SPAN * self.log_width)
        if self.has_wake:
            f_w, spread = self.wake_frequency(params), math.exp(LOGNORMAL_SPAN * self.wake_log_width)
            lo, hi = min(lo, f_w / spread), max(hi, f_w * spread)
        return lo, hi

    def knots_hz(self, params: TrainParameters) -> np.ndarray:
        """Frequencies (Hz) where S may have a kink or a step.

        A table's frequencies at the train's speed (times the
        Strouhal-similarity scale U / U0): S is linear between them, so a
        grid holds them and no Simpson pair of steps spans one. Empty for
        the log-normal band, which is smooth.

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> force = BuffetingForce(table_f_hz=[1.0, 3.0], table_psd=[2.0, 2.0], table_speed_mps=51.15)
        >>> force.knots_hz(preset("sakuma2008-table2")).tolist()
        [2.0, 6.0]
        """
        if not self.is_tabulated:
            self.check(params)
            return np.zeros(0)
        return np.asarray(self.table_f_hz) * self.similarity_scale(params)

    def psd(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """S(f), (N/m)^2/Hz, at the train's speed.

        For a per-car table, the mean of its rows (the reference spectrum).

        Parameters
        ----------
        params : TrainParameters
            The train (U > 0).
        f_hz : array_like
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray
            Same shape as ``f_hz``.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import BuffetingForce, preset
        >>> p, force = preset("sakuma2008-table2"), BuffetingForce()
        >>> f = np.geomspace(*force.band_hz(p), 4001)
        >>> round(float(np.trapezoid(force.psd(p, f), f) / force.variance(p)), 6)
        1.0
        """
        f = np.asarray(f_hz, dtype=float)
        if np.any(~np.isfinite(f) | (f < 0)):
            raise InputError(f"f_hz = {f!r} is out of range; allowed range [0, inf) Hz")
        if self.is_tabulated:
            return self._car_tables(params, f).mean(axis=0)
        return _lognormal(f, self.centre_frequency(params), self.log_width, self.variance(params))

    def _car_tables(self, params: TrainParameters, f: np.ndarray) -> np.ndarray:
        """The table's rows at the train's speed, interpolated at f: (n_rows, *f.shape)."""
        assert self.table_f_hz is not None  # only a table has rows
        scale = self.similarity_scale(params)
        return scale**3 * np.array([np.interp(f / scale, self.table_f_hz, row, left=0.0, right=0.0)
                                    for row in self._table()])

    def car_factors(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """The field's amplitude on each car, a_j = I_j sqrt(S_j / S).

        Shape (n_f, N).

        The cross-spectrum of the field between a point on car i and one on
        car j is a_i a_j times that of the reference spectrum S (`psd`); 1
        on every car for the uniform field, I_j for an intensity profile,
        and for a per-car table also sqrt(S_j / S) (0 where S = 0).

        Parameters
        ----------
        params : TrainParameters
            The train (its n_cars and speed U).
        f_hz : array_like, shape (n_f,)
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray, shape (n_f, N)

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> BuffetingForce(intensity=(1, 1, 1, 1, 2)).car_factors(preset("sakuma2008-table2"), [3.0]).tolist()
        [[1.0, 1.0, 1.0, 1.0, 2.0]]
        """
        self.check(params)
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        factors = np.ones((f.size, params.n_cars))
        if self.is_per_car:
            rows = self._car_tables(params, f)
            mean = rows.mean(axis=0)
            filled = mean > 0
            factors = np.where(filled[:, None], np.sqrt(rows.T / np.where(filled, mean, 1.0)[:, None]), 0.0)
        if self.intensity is not None:
            factors = factors * np.asarray(self.intensity)
        return factors

    def wake_frequency(self, params: TrainParameters) -> float:
        """f_W = St_W U / H of the wake load, Hz.

        H is ``wake_height_m``, by default 2a (the model train's diameter).

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> round(BuffetingForce(wake_C_W=0.1, wake_height_m=4.0).wake_frequency(preset("sakuma2008-table2")), 4)
        5.115
        """
        U = self.check(params)
        return self.wake_strouhal * U / (2 * params.radius if self.wake_height_m is None else self.wake_height_m)

    def wake_variance(self, params: TrainParameters) -> float:
        """Variance of the wake load's lateral force, N^2.

        (C_W rho_f U^2 pi a^2 / 2)^2.

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> BuffetingForce().wake_variance(preset("sakuma2008-table2"))
        0.0
        """
        U = self.check(params)
        return (self.wake_C_W * 0.5 * params.rho_f * U * U * math.pi * params.radius**2) ** 2

    def wake_arm(self, params: TrainParameters) -> float:
        """zeta of the wake load on the tail car, m.

        ``wake_arm_m``, by default +l*: the tail car's rear end.

        Parameters
        ----------
        params : TrainParameters
            The train.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> BuffetingForce(wake_C_W=0.05).wake_arm(preset("sakuma2008-table2"))
        12.5
        """
        self.check(params)
        return float(params.per_car("car_length")[-1]) / 2 if self.wake_arm_m is None else self.wake_arm_m

    def wake_psd(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """PSD of the wake load's lateral force, N^2/Hz.

        The log-normal band around f_W (0 without a wake load).

        Parameters
        ----------
        params : TrainParameters
            The train.
        f_hz : array_like
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray
            Same shape as ``f_hz``.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import BuffetingForce, preset
        >>> p, wake = preset("sakuma2008-table2"), BuffetingForce(wake_C_W=0.05)
        >>> f = np.geomspace(*wake.band_hz(p), 8001)
        >>> round(float(np.trapezoid(wake.wake_psd(p, f), f) / wake.wake_variance(p)), 6)
        1.0
        """
        f = np.asarray(f_hz, dtype=float)
        if np.any(~np.isfinite(f) | (f < 0)):
            raise InputError(f"f_hz = {f!r} is out of range; allowed range [0, inf) Hz")
        if not self.has_wake:
            return np.zeros_like(f)
        return _lognormal(f, self.wake_frequency(params), self.wake_log_width, self.wake_variance(params))

    def decay_rate(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """Corcos decay 2 pi f / (kappa V_E) of the coherence, 1/m.

        Zero for the frozen field (and for kappa = inf).

        Parameters
        ----------
        params : TrainParameters
            The train.
        f_hz : array_like
            Frequencies, Hz.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> force = BuffetingForce(coherence="corcos", kappa=2.0)
        >>> round(float(force.decay_rate(preset("sakuma2008-table2"), 3.0)), 4)
        0.1152
        """
        f = np.asarray(f_hz, dtype=float)
        if self.kappa is None or math.isinf(self.kappa):  # the frozen field has no kappa, a Corcos one has
            return np.zeros_like(f)
        return 2 * math.pi * f / (self.kappa * self.convection_speed(params))
