"""Track irregularity: the lateral alignment as a frozen random field of distance.

`TrackIrregularity` is the alignment eta(s) of the track (m, positive toward
+y), a stationary Gaussian field of the track coordinate s, given by its
one-sided spatial PSD S(Omega) in m^2/(rad/m) over the spatial angular
frequency Omega = 2 pi / lambda (rad/m): a published spectrum (the German
high-speed low- and high-disturbance spectra of ORE B176) or a user table,
optionally limited to a band of wavelengths. A train at speed U meets it as a
frozen field: wheelset w, a distance x_w behind the head, sees
y_t[w](t) = eta(U t - x_w) and the track direction psi_t[w] = -y_t[w]'/U, the
plant's ``"track"`` inputs (`trainss.plant`). The wheelsets see one field
delayed by x_w / U, so the inputs' cross-spectral matrix is rank one.

Methods give the spatial PSD, the temporal PSD S_y(f) = (2 pi / U) S(2 pi f / U)
(one-sided, m^2/Hz), the plant inputs' spectral factor and cross-spectral
matrix, and a seeded realisation in time. docs/ride.md gives the formulas, the
constants and their sources.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.optimize

from ._arguments import check_params
from ._checks import (
    equally_spaced_times,
    increasing_grid,
    nonnegative_values,
    one_of,
    positive_int,
    real_points,
    real_scalar,
)
from ._limits import BUFFETING_RECORD_VALUES, MAX_PHASE, require_count
from .errors import InputError, InputTypeError
from .model import coordinate_layout
from .parameters import LARGEST_MAGNITUDE, TrainParameters

__all__ = ["TrackIrregularity", "TrackRealisation", "TRACK_SPECTRA", "GERMAN_SPECTRA"]

GERMAN_SPECTRA = {"german-low": (2.119e-7, 0.8246, 0.0206), "german-high": (6.125e-7, 0.8246, 0.0206)}
"""ORE B176 lateral alignment, S(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2)):
(A in m^2 rad/m, Omega_c and Omega_r in rad/m) of the low- and high-disturbance levels, one-sided in Omega."""

TRACK_SPECTRA = tuple(GERMAN_SPECTRA) + ("table",)
"""The spectra `TrackIrregularity` knows: the published ones by name, and ``"table"`` (a user's table)."""

SHORTEST_WAVELENGTH_M = 1.0
"""Without band limits a published spectrum is integrated from this wavelength up: shorter
waves are rail roughness, not alignment (the spectra were fitted to track-recording data of
metre wavelengths and longer); tests/test_ride.py shows that going down to 0.25 m moves the
W_d-weighted RMS and the classic Sperling Wz by less than 5e-4 (relative), the unweighted floor
acceleration by some 7 %: that RMS depends on the band."""

LONG_WAVE_TAIL = 1e-3
"""... up to the wavelength beyond which this fraction of the field's variance lies: the
published spectra level off at long wavelengths, where the train follows the track
(displacement RMS values low by about half this fraction; accelerations unchanged)."""

_INPUT_KINDS = ("wavenumber", "frequency", "wavelength")


@dataclass(frozen=True)
class TrackIrregularity:
    """The track's lateral alignment as a frozen random field.

    A stationary Gaussian field eta(s) of the track coordinate s (m), with
    the one-sided spatial PSD S(Omega), m^2/(rad/m), Omega = 2 pi / lambda in
    rad/m, so that the variance is the integral of S over Omega from 0 to
    infinity. ``spectrum`` names a published spectrum (`GERMAN_SPECTRA`:
    ``"german-low"``, ``"german-high"``, ORE B176's low and high disturbance
    levels) or is ``"table"`` for a user table (`from_table`: log-log
    interpolation between its points, zero outside them).

    Parameters
    ----------
    spectrum : {"german-low", "german-high", "table"}
        The spectrum.
    wavelengths_m : tuple of float, optional
        ``(shortest, longest)`` wavelength of the band the field holds (m,
        0 < shortest < longest); S is zero outside it. Default: every
        wavelength of the spectrum (for a published one the response is
        integrated from `SHORTEST_WAVELENGTH_M` up to the wavelength beyond
        which `LONG_WAVE_TAIL` of the variance lies).
    table_wavenumber_radpm : sequence of float, optional
        Increasing Omega of a table, rad/m (> 0; at least 2); with
        ``spectrum="table"`` only.
    table_psd : sequence of float, optional
        One-sided S at ``table_wavenumber_radpm``, m^2/(rad/m) (> 0).

    Examples
    --------
    >>> from trainss import TrackIrregularity
    >>> track = TrackIrregularity("german-low")
    >>> round(track.variance(wavelengths_m=(3.0, 25.0)) ** 0.5 * 1e3, 3)   # EN 13848's D1 band, mm
    0.714
    >>> round(float(track.temporal_psd(300 / 3.6, 1.0)), 9)                # m^2/Hz at 300 km/h
    2.594e-06
    """

    spectrum: str = "german-low"
    wavelengths_m: tuple | None = None
    table_wavenumber_radpm: tuple | None = None
    table_psd: tuple | None = None

    input_group: ClassVar[str] = "track"
    """The plant input group the field drives (`trainss.plant`)."""
    name: ClassVar[str] = "track"
    """Its name in a `trainss.RideResponse`."""

    def __post_init__(self) -> None:
        one_of("spectrum", self.spectrum, TRACK_SPECTRA)
        is_table = self.spectrum == "table"
        given = (self.table_wavenumber_radpm is not None, self.table_psd is not None)
        if is_table and not all(given):
            raise InputError("spectrum = 'table' needs table_wavenumber_radpm and table_psd (or build it with "
                             "TrackIrregularity.from_table)")
        if not is_table and any(given):
            raise InputError(f"table_wavenumber_radpm and table_psd are for spectrum = 'table'; spectrum = "
                             f"{self.spectrum!r} is a published spectrum")
        if is_table:
            omega = increasing_grid("table_wavenumber_radpm", self.table_wavenumber_radpm, low=0.0, low_open=True,
                                    unit="rad/m", min_size=2)
            psd = nonnegative_values("table_psd", self.table_psd, shape=omega.shape, unit="m^2/(rad/m)")
            if np.any(psd <= 0):
                at = int(np.argmax(psd <= 0))
                raise InputError(f"table_psd[{at}] = {psd[at]!r} m^2/(rad/m) is not > 0: the table is interpolated "
                                 "log-log (a power law between points); allowed range (0, inf)")
            object.__setattr__(self, "table_wavenumber_radpm", tuple(float(v) for v in omega))
            object.__setattr__(self, "table_psd", tuple(float(v) for v in psd))
        if self.wavelengths_m is not None:
            band = self.wavelengths_m
            if isinstance(band, (str, bytes)) or not hasattr(band, "__len__") or len(band) != 2:
                raise InputTypeError(f"wavelengths_m = {band!r} is not a pair (shortest, longest) of wavelengths in m")
            shortest = real_scalar("wavelengths_m[0]", band[0], low=0.0, low_open=True, unit="m")
            longest = real_scalar("wavelengths_m[1]", band[1], low=shortest, low_open=True, unit="m")
            object.__setattr__(self, "wavelengths_m", (shortest, longest))
        low, high = self.wavenumber_band()
        if not low < high:  # a table's range misses the band given
            nodes, _ = self._table()
            raise InputError(f"wavelengths_m = {self.wavelengths_m!r} m does not overlap the table's wavelengths "
                             f"{2 * math.pi / nodes[-1]:.4g}-{2 * math.pi / nodes[0]:.4g} m")

    @classmethod
    def from_table(cls, x: Any, psd: Any, *, x_kind: str = "wavenumber", per: str = "wavenumber",
                   two_sided: bool = False, wavelengths_m: tuple | None = None) -> TrackIrregularity:
        """A field from a tabulated spatial PSD in any common convention.

        Parameters
        ----------
        x : sequence of float
            Where the PSD is given (> 0): spatial angular frequency Omega in
            rad/m (``x_kind="wavenumber"``), spatial frequency n = 1/lambda in
            cycles/m (``"frequency"``) or wavelength lambda in m
            (``"wavelength"``); any order.
        psd : sequence of float
            The PSD at ``x`` (> 0), per unit of Omega (``per="wavenumber"``,
            m^2/(rad/m)) or of n (``per="frequency"``, m^2/(cycle/m)).
        x_kind : {"wavenumber", "frequency", "wavelength"}
            What ``x`` holds.
        per : {"wavenumber", "frequency"}
            The unit the PSD is a density in: S_Omega = S_n / (2 pi).
        two_sided : bool
            True for a two-sided PSD (defined on -inf..inf, half the
            one-sided value): it is doubled.
        wavelengths_m : tuple of float, optional
            Band limits, as in `TrackIrregularity`.

        Returns
        -------
        TrackIrregularity

        Examples
        --------
        >>> from trainss import TrackIrregularity
        >>> t = TrackIrregularity.from_table([314.16, 50.0, 10.0], [4.6657e-3, 2.3194e-4, 6.1608e-6],
        ...                                  x_kind="wavelength", per="frequency")
        >>> round(t.table_wavenumber_radpm[0], 5), t.spectrum
        (0.02, 'table')
        """
        one_of("x_kind", x_kind, _INPUT_KINDS)
        one_of("per", per, ("wavenumber", "frequency"))
        if not isinstance(two_sided, (bool, np.bool_)):
            raise InputTypeError(f"two_sided = {two_sided!r} is not True or False")
        x = real_points("x", x, low=0.0, low_open=True, unit={"wavenumber": "rad/m", "frequency": "1/m",
                                                                "wavelength": "m"}[x_kind])
        values = nonnegative_values("psd", psd, shape=x.shape, unit=f"m^2/({'rad' if per == 'wavenumber' else '1'}/m)")
        omega = {"wavenumber": x, "frequency": 2 * np.pi * x, "wavelength": 2 * np.pi / x}[x_kind]
        values = values / (2 * np.pi) if per == "frequency" else values
        values = 2 * values if two_sided else values
        order = np.argsort(omega)
        if np.any(np.diff(omega[order]) <= 0):
            raise InputError(f"x = {x.tolist()!r} repeats a point; give each {x_kind} once")
        return cls("table", wavelengths_m=wavelengths_m, table_wavenumber_radpm=tuple(omega[order]),
                   table_psd=tuple(values[order]))

    @property
    def label(self) -> str:
        """A short name of the spectrum for legends and reports.

        Examples
        --------
        >>> from trainss import TrackIrregularity
        >>> TrackIrregularity("german-high").label
        'track: German high disturbance (ORE B176)'
        """
        names = {"german-low": "track: German low disturbance (ORE B176)",
                 "german-high": "track: German high disturbance (ORE B176)", "table": "track: tabulated alignment"}
        band = "" if self.wavelengths_m is None else f", {self.wavelengths_m[0]:g}-{self.wavelengths_m[1]:g} m"
        return names[self.spectrum] + band

    # ---- the spatial spectrum ------------------------------------------------------------------
    def _table(self) -> tuple[tuple, tuple]:
        """A table's (Omega, S) points."""
        omega, psd = self.table_wavenumber_radpm, self.table_psd
        assert omega is not None and psd is not None  # spectrum = "table": __post_init__ checked both
        return omega, psd

    def _unlimited_psd(self, omega: np.ndarray) -> np.ndarray:
        """S(Omega) of the spectrum itself, without the band limits."""
        if self.spectrum == "table":
            table_omega, table_psd = self._table()
            nodes, values = np.log(table_omega), np.log(table_psd)
            inside = (omega >= table_omega[0]) & (omega <= table_omega[-1])
            safe = np.where(inside, omega, table_omega[0])
            return np.where(inside, np.exp(np.interp(np.log(safe), nodes, values)), 0.0)
        A, c, r = GERMAN_SPECTRA[self.spectrum]
        with np.errstate(over="ignore"):  # beyond 1e77 rad/m the product overflows to inf: S is 0, its limit
            w2 = omega * omega
            return A * c * c / ((w2 + r * r) * (w2 + c * c))

    def _cumulative(self, omega: float) -> float:
        """The spectrum's variance between 0 and Omega (no band limits), m^2, in closed form."""
        if self.spectrum == "table":
            nodes = np.asarray(self.table_wavenumber_radpm)
            top = min(max(omega, nodes[0]), nodes[-1])
            edges = np.append(nodes[nodes < top], top)
            low_s = self._unlimited_psd(edges[:-1])
            ratio = edges[1:] / edges[:-1]
            power = np.log(self._unlimited_psd(edges[1:]) / low_s) / np.log(ratio)
            # a power law S_i (Omega / Omega_i)^p integrated over each segment
            near_log = np.abs(power + 1) < 1e-12
            safe = np.where(near_log, 0.0, power + 1)
            pieces = np.where(near_log, low_s * edges[:-1] * np.log(ratio),
                              low_s * edges[:-1] * (ratio ** safe - 1) / np.where(near_log, 1.0, safe))
            return float(np.sum(pieces))
        A, c, r = GERMAN_SPECTRA[self.spectrum]
        if math.isinf(omega):
            return A * c * c * math.pi / (2 * c * r * (c + r))
        # 1 / ((x^2 + r^2)(x^2 + c^2)) = (1 / (x^2 + r^2) - 1 / (x^2 + c^2)) / (c^2 - r^2)
        return A * c * c * (math.atan(omega / r) / r - math.atan(omega / c) / c) / (c * c - r * r)

    def wavenumber_band(self) -> tuple[float, float]:
        """(Omega_low, Omega_high), rad/m: the band a response integrates.

        The band limits when given (within a table's range); else a table's
        range, or, for a published spectrum, from the wavelength beyond which
        `LONG_WAVE_TAIL` of the variance lies down to `SHORTEST_WAVELENGTH_M`.

        Returns
        -------
        tuple of float

        Examples
        --------
        >>> import math
        >>> from trainss import TrackIrregularity
        >>> low, high = TrackIrregularity("german-low", wavelengths_m=(1.0, 120.0)).wavenumber_band()
        >>> round(2 * math.pi / high, 6), round(2 * math.pi / low, 6)
        (1.0, 120.0)
        """
        if self.spectrum == "table":
            nodes, _ = self._table()
            low, high = nodes[0], nodes[-1]
        else:
            high = 2 * math.pi / SHORTEST_WAVELENGTH_M
            total = self._cumulative(math.inf)
            low = scipy.optimize.brentq(lambda w: self._cumulative(w) - LONG_WAVE_TAIL * total, 1e-12, high,
                                        xtol=1e-16, rtol=1e-12)
        if self.wavelengths_m is not None:
            shortest, longest = self.wavelengths_m
            if self.spectrum == "table":
                low, high = max(low, 2 * math.pi / longest), min(high, 2 * math.pi / shortest)
            else:
                low, high = 2 * math.pi / longest, 2 * math.pi / shortest
        return float(low), float(high)

    def spatial_psd(self, wavenumber_radpm: Any) -> np.ndarray:
        """S(Omega), one-sided, m^2/(rad/m), zero outside the band limits.

        Parameters
        ----------
        wavenumber_radpm : array_like
            Spatial angular frequencies Omega = 2 pi / lambda, rad/m (>= 0).

        Returns
        -------
        ndarray
            Same shape as ``wavenumber_radpm``.

        Examples
        --------
        >>> import math
        >>> from trainss import TrackIrregularity
        >>> s = TrackIrregularity("german-high").spatial_psd(2 * math.pi / 50.0)   # a 50 m wave
        >>> round(float(2 * math.pi * s), 8)          # per cycle/m, as GENSYS tabulates ORE B176's high level
        0.00023194
        """
        omega = nonnegative_values("wavenumber_radpm", wavenumber_radpm, unit="rad/m")
        psd = self._unlimited_psd(omega)
        if self.wavelengths_m is not None:
            low, high = 2 * math.pi / self.wavelengths_m[1], 2 * math.pi / self.wavelengths_m[0]
            psd = np.where((omega >= low) & (omega <= high), psd, 0.0)
        return psd

    def variance(self, wavelengths_m: tuple | None = None) -> float:
        """The field's variance over a band of wavelengths, m^2.

        Parameters
        ----------
        wavelengths_m : tuple of float, optional
            ``(shortest, longest)``, m; default the band the response
            integrates (`wavenumber_band`).

        Returns
        -------
        float
            The integral of S over the band (closed form: the published
            spectra's partial fractions, a table's power-law segments).

        Examples
        --------
        >>> from trainss import TrackIrregularity
        >>> round(TrackIrregularity("german-high").variance((1.0, 70.0)) ** 0.5 * 1e3, 2)   # mm
        2.37
        """
        low, high = self.wavenumber_band()
        if wavelengths_m is not None:
            band = TrackIrregularity(self.spectrum, wavelengths_m, self.table_wavenumber_radpm, self.table_psd)
            assert band.wavelengths_m is not None  # given, so checked into a pair
            shortest, longest = band.wavelengths_m
            low, high = max(low, 2 * math.pi / longest), min(high, 2 * math.pi / shortest)
        return max(self._cumulative(high) - self._cumulative(low), 0.0) if high > low else 0.0

    # ---- what a train at speed U meets ----------------------------------------------------------
    def temporal_psd(self, U: float, f_hz: Any) -> np.ndarray:
        """S_y(f) = (2 pi / U) S(2 pi f / U), m^2/Hz, one-sided.

        What a wheelset at speed U sees: its variance over f equals the
        field's over Omega.

        Parameters
        ----------
        U : float
            Train speed, m/s (> 0).
        f_hz : array_like
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray
            Same shape as ``f_hz``.

        Examples
        --------
        >>> from trainss import TrackIrregularity
        >>> round(float(TrackIrregularity("german-low").temporal_psd(83.333, 0.5)), 9)
        8.639e-06
        """
        U = real_scalar("U", U, low=1 / LARGEST_MAGNITUDE, high=LARGEST_MAGNITUDE, unit="m/s")
        f = nonnegative_values("f_hz", f_hz, unit="Hz")
        with np.errstate(over="ignore"):  # 2 pi f / U beyond double range is Omega = inf, where S is 0
            omega = 2 * math.pi * f / U
        return (2 * math.pi / U) * self.spatial_psd(omega)

    def _wheelsets(self, params: TrainParameters):
        """The train's layout, refused unless it stands on wheelsets and moves."""
        check_params(params)
        layout = coordinate_layout(params)
        if not layout.n_wheelsets:
            raise InputError("a TrackIrregularity needs a train on wheelsets: a BogieTrainParameters train with "
                             "bogies='free' (the paper's car and held bogie frames have no track input)")
        if not 1 / LARGEST_MAGNITUDE <= params.U <= LARGEST_MAGNITUDE:
            raise InputError(f"a TrackIrregularity needs a moving train; U = {params.U!r} m/s, allowed range "
                             f"[{1 / LARGEST_MAGNITUDE:g}, {LARGEST_MAGNITUDE:g}] m/s")
        return layout

    def band_hz(self, params: TrainParameters) -> tuple[float, float]:
        """The temporal band U Omega / (2 pi) of `wavenumber_band`, Hz.

        Parameters
        ----------
        params : TrainParameters
            A train on wheelsets, at its speed U > 0.

        Returns
        -------
        tuple of float

        Examples
        --------
        >>> from trainss import TrackIrregularity, preset
        >>> track = TrackIrregularity("german-low", wavelengths_m=(1.0, 120.0))
        >>> [round(f, 4) for f in track.band_hz(preset("hs-bogie", n_cars=1))]
        [0.6944, 83.3333]
        """
        self._wheelsets(params)
        low, high = self.wavenumber_band()
        return params.U * low / (2 * math.pi), params.U * high / (2 * math.pi)

    def grid_spacing(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """The largest grid step (Hz) that resolves the wheelsets' delays.

        A car's floor meets the field at its wheelsets, up to a span d (its
        front wheelset to its rear one) apart, so its PSD ripples in f with
        the period U / d: the step is U / (8 d) at every frequency.

        Parameters
        ----------
        params : TrainParameters
            A train on wheelsets, at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz.

        Returns
        -------
        ndarray
            Same shape as ``f_hz``.

        Examples
        --------
        >>> from trainss import TrackIrregularity, preset
        >>> step = TrackIrregularity().grid_spacing(preset("hs-bogie", n_cars=1), [1.0, 50.0])
        >>> step.round(4).tolist()                 # U / (8 x 20 m) at 300 km/h
        [0.5208, 0.5208]
        """
        layout = self._wheelsets(params)
        on = layout.wheelset_bogie[None, :]
        x = np.broadcast_to(layout.wheelset_x, (layout.n_cars, layout.n_wheelsets))
        first = np.where(on == layout.front_bogie[:, None], x, np.inf).min(axis=1)
        last = np.where(on == layout.rear_bogie[:, None], x, -np.inf).max(axis=1)
        span = float(np.max(last - first))
        return np.full(np.shape(f_hz), params.U / (8 * span))

    def frequency_points(self, params: TrainParameters) -> np.ndarray:
        """A table's points at the train's speed, Hz.

        U Omega / (2 pi) of each point; none for a published spectrum.

        Parameters
        ----------
        params : TrainParameters
            A train on wheelsets, at its speed U > 0.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> from trainss import TrackIrregularity, preset
        >>> TrackIrregularity().frequency_points(preset("hs-bogie", n_cars=1)).size
        0
        """
        self._wheelsets(params)
        if self.spectrum != "table":
            return np.zeros(0)
        return params.U * np.asarray(self.table_wavenumber_radpm) / (2 * math.pi)

    def input_factor(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """Spectral factor L of the plant's track inputs, (n_f, 2 W, 1).

        The inputs (``y_t[1]``, ``psi_t[1]``, ``y_t[2]``, ...; W wheelsets
        from the head, `trainss.plant`) have the cross-spectral matrix
        L L^H: wheelset w meets the field x_w / U after the head, so
        y_t[w] = sqrt(S_y(f)) e^{-i omega x_w / U} per unit complex amplitude
        and psi_t[w] = -(i omega / U) y_t[w].

        Parameters
        ----------
        params : TrainParameters
            A train on wheelsets (a `trainss.BogieTrainParameters` with
            ``bogies="free"``) at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray, complex

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import TrackIrregularity, preset
        >>> car = preset("hs-bogie", n_cars=1)
        >>> L = TrackIrregularity().input_factor(car, [1.0])
        >>> L.shape, bool(np.isclose(abs(L[0, 0, 0]) ** 2, TrackIrregularity().temporal_psd(car.U, 1.0)))
        ((1, 8, 1), True)
        """
        layout = self._wheelsets(params)
        f = real_points("f_hz", f_hz, low=0.0, unit="Hz")
        omega = 2 * np.pi * f
        U = float(params.U)
        delayed = np.sqrt(self.temporal_psd(U, f))[:, None] * np.exp(-1j * np.outer(omega, layout.wheelset_x) / U)
        factor = np.empty((f.size, 2 * layout.n_wheelsets, 1), dtype=complex)
        factor[:, 0::2, 0] = delayed
        factor[:, 1::2, 0] = (-1j * omega / U)[:, None] * delayed
        return factor

    def input_csd(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """Cross-spectral matrix of the plant's track inputs.

        Shape (n_f, 2 W, 2 W).

        L L^H of `input_factor`: S_vw(f) = S_y(f) e^{-i omega (x_v - x_w) / U}
        between the y_t of wheelsets v and w, times -i omega / U for each
        psi_t on the left and +i omega / U for each on the right; rank one.
        m^2/Hz (m rad/Hz, rad^2/Hz), one-sided.

        Parameters
        ----------
        params : TrainParameters
            A train on wheelsets at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray, complex, Hermitian in its last two axes

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import TrackIrregularity, preset
        >>> S = TrackIrregularity().input_csd(preset("hs-bogie", n_cars=1), [0.5, 2.0])
        >>> S.shape, int(np.linalg.matrix_rank(S[1]))
        ((2, 8, 8), 1)
        """
        factor = self.input_factor(params, f_hz)
        return factor @ np.conj(factor.transpose(0, 2, 1))

    def realisation(self, params: TrainParameters, timepts: Any, *, seed: int = 0) -> TrackRealisation:
        """A seeded sample of the plant's track inputs in time.

        The spectral representation on a spatial FFT grid: eta(s) = Re sum_k
        X_k e^{i Omega_k s} with Omega_k = 2 pi k / P and independent complex
        Gaussian X_k, E|X_k|^2 = 2 S(Omega_k) 2 pi / P, so eta is Gaussian,
        stationary and P-periodic, with P at least the record's distance plus
        the train's length. Each wheelset's y_t = eta(U t - x_w) and
        psi_t = -eta'(U t - x_w) are summed exactly at its own s (one inverse
        FFT per input, its delay a phase). Its expected variance is the sum
        of S 2 pi / P over Omega in [2 pi / P, pi / (U dt)).

        Parameters
        ----------
        params : TrainParameters
            A train on wheelsets at its speed U > 0.
        timepts : array_like
            Equally spaced, increasing times, s.
        seed : int
            Seed of `numpy.random.default_rng` (>= 0).

        Returns
        -------
        TrackRealisation

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import TrackIrregularity, preset
        >>> car = preset("hs-bogie", n_cars=1)
        >>> r = TrackIrregularity(wavelengths_m=(2.0, 200.0)).realisation(car, np.arange(0.0, 60.0, 0.01), seed=1)
        >>> r.inputs.shape, r.input_labels[:2]
        ((6000, 8), ['y_t[1]', 'psi_t[1]'])
        """
        layout = self._wheelsets(params)
        timepts, dt = equally_spaced_times("timepts", timepts)
        seed = positive_int("seed", seed, minimum=0)
        U = float(params.U)
        step = U * dt
        reach = float(layout.wheelset_x.max()) + step * timepts.size
        size = 1 << max(1, math.ceil(math.log2(reach / step)))
        require_count(f"the track realisation ({size} samples x {2 * layout.n_wheelsets} inputs)",
                      size * 2 * layout.n_wheelsets, BUFFETING_RECORD_VALUES, "values", "shorten timepts")
        period = size * step
        omega = 2 * np.pi * np.arange(1, size // 2) / period
        low, high = self.wavenumber_band()
        if not np.any((omega >= low) & (omega <= high)):
            raise InputError(f"timepts: a record of {timepts.size} steps of U dt = {step:.3g} m resolves wavelengths "
                             f"{2 * step:.3g}-{period:.3g} m, none in the field's band {2 * math.pi / high:.3g}-"
                             f"{2 * math.pi / low:.3g} m; lengthen the record or shorten the step")
        reach_s = max(abs(U * timepts[0]), abs(U * timepts[-1])) + float(layout.wheelset_x.max())
        if not omega[-1] * reach_s < MAX_PHASE:
            raise InputError(f"timepts reach {reach_s:.3g} m along the track, where the phase Omega s of its shortest "
                             f"wave exceeds {MAX_PHASE:g} rad and keeps no digits; start the record nearer t = 0")
        rng = np.random.default_rng(seed)
        amplitude = np.sqrt(self.spatial_psd(omega) * 2 * np.pi / period) * (
            rng.standard_normal(omega.size) + 1j * rng.standard_normal(omega.size))
        inputs = np.empty((timepts.size, 2 * layout.n_wheelsets))
        coefficients = np.zeros(size // 2 + 1, dtype=complex)
        for w, x in enumerate(layout.wheelset_x):
            # eta at s_n = U t_0 - x_w + n U dt: irfft's (1/size) sum over k of 2 Re(c_k e^{i 2 pi k n / size})
            shifted = amplitude * np.exp(1j * omega * (U * timepts[0] - x))
            # psi_t = -y_t'/U = -eta'(s): Re(X e^{i Omega s}) has the slope Re(i Omega X e^{i Omega s})
            for column, factor in ((2 * w, 1.0), (2 * w + 1, -1j * omega)):
                coefficients[1:-1] = 0.5 * size * factor * shifted
                inputs[:, column] = np.fft.irfft(coefficients, n=size)[:timepts.size]
        labels = [f"{s}[{w}]" for w in range(1, layout.n_wheelsets + 1) for s in ("y_t", "psi_t")]
        return TrackRealisation(timepts=timepts, inputs=inputs, input_labels=labels, period_m=period,
                                band_radpm=(float(omega[0]), float(omega[-1])), seed=seed)


@dataclass(frozen=True)
class TrackRealisation:
    """A sample of the track inputs of a train in time.

    Attributes
    ----------
    timepts : ndarray, shape (n_t,)
        Times, s.
    inputs : ndarray, shape (n_t, 2 W)
        ``y_t[w]`` (m) and ``psi_t[w]`` (rad) of every wheelset, in the
        plant's order (``input_labels``): ``control.forced_response(sys,
        timepts, inputs.T)`` on a plant with ``inputs="track"``.
    input_labels : list of str
        The plant's track input names.
    period_m : float
        The sample is periodic in s with this period, m.
    band_radpm : tuple of float
        The lowest and highest Omega of the sample's cosines, rad/m.
    seed : int
        The seed it was drawn with.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import TrackIrregularity, preset
    >>> r = TrackIrregularity().realisation(preset("hs-bogie", n_cars=1), np.arange(0.0, 10.0, 0.01), seed=3)
    >>> r.y_t.shape
    (1000, 4)
    """

    timepts: np.ndarray
    inputs: np.ndarray
    input_labels: list
    period_m: float
    band_radpm: tuple
    seed: int = 0

    @property
    def y_t(self) -> np.ndarray:
        """The alignment under each wheelset, m, (n_t, W)."""
        return self.inputs[:, 0::2]

    @property
    def psi_t(self) -> np.ndarray:
        """The track direction under each wheelset, rad, (n_t, W)."""
        return self.inputs[:, 1::2]
