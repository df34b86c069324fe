"""The ride response's results: one source's statistics (`RideStatistics`) and the whole (`RideResponse`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import control
import numpy as np

from .._checks import one_of
from ..comfort import SPERLING_RESOLUTION_HZ, en12299_comfort_class, sperling_comfort_class
from ..plots import plot_ride_response

__all__ = ["RideStatistics", "RideResponse", "COMBINED"]

COMBINED = "combined"
"""The name of the sum of every source's PSD in a `RideResponse` (no source may take it)."""



@dataclass(frozen=True)
class RideStatistics:
    """One source's (or the sum's) statistics versus speed.

    RMS values are the square roots of the one-sided PSDs' integrals over
    each speed's grid (Simpson's rule on near-even pairs of steps, with
    non-negative weights, as `trainss.buffeting_response`); NaN at a speed where the train has no stationary
    response. Floor quantities are at the result's ``positions`` (front
    pivot, centre, rear pivot at floor height).

    Attributes
    ----------
    y_rms_m : ndarray
        Lateral displacement of each car's centre of gravity, m,
        (n_speeds, N).
    alpha_rms_rad : ndarray
        Yaw of each car, rad, (n_speeds, N).
    roll_rms_rad : ndarray or None
        Roll of each car, rad, (n_speeds, N); None for a body that does not
        roll (the paper's car, ``roll=False``).
    stroke_rms_m : ndarray
        Secondary lateral stroke (body minus bogie frame at the air-spring
        height; the paper's car: the body at the supports), front and rear,
        m, (n_speeds, N, 2).
    accel_rms_mps2 : ndarray
        Floor acceleration a body-fixed accelerometer reads (with -g phi on a
        rolling body), m/s^2, (n_speeds, N, n_positions).
    a_wd_rms_mps2 : ndarray
        Its ISO 2631-1 / EN 12299 W_d-weighted RMS, m/s^2, (n_speeds, N,
        n_positions).
    wz : ndarray
        Sperling's lateral ride index Wz of it (`trainss.sperling_wz`, by the
        result's ``wz_method``), 1, (n_speeds, N, n_positions).
    a_yp95_mps2 : ndarray or None
        EN 12299's a_YP95 of it, the 95th percentile of the 5 s RMS values
        of the W_d-weighted acceleration, from its PSD
        (`trainss.en12299_lateral_comfort_from_psd`), m/s^2, (n_speeds, N,
        n_positions); None without ``en12299``.
    psd_y : ndarray or None
        PSD of y, m^2/Hz, (n_speeds, N, n_f), on the result's ``psd_f_hz``.
    psd_stroke : ndarray or None
        PSD of the secondary strokes, m^2/Hz, (n_speeds, N, 2, n_f).
    psd_accel : ndarray or None
        PSD of the floor accelerations, (m/s^2)^2/Hz, (n_speeds, N,
        n_positions, n_f).

    Examples
    --------
    >>> from trainss import BuffetingForce, preset, ride_response
    >>> stats = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).combined
    >>> stats.a_wd_rms_mps2.shape, stats.roll_rms_rad is None
    ((1, 2, 3), True)
    """

    y_rms_m: np.ndarray
    alpha_rms_rad: np.ndarray
    roll_rms_rad: np.ndarray | None
    stroke_rms_m: np.ndarray
    accel_rms_mps2: np.ndarray
    a_wd_rms_mps2: np.ndarray
    wz: np.ndarray
    a_yp95_mps2: np.ndarray | None = None
    psd_y: np.ndarray | None = field(default=None, repr=False)
    psd_stroke: np.ndarray | None = field(default=None, repr=False)
    psd_accel: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_mv_lateral(self) -> np.ndarray | None:
        """6 a_YP95: the lateral part of EN 12299's mean comfort index N_MV.

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> stats = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).combined
        >>> bool((stats.n_mv_lateral == 6 * stats.a_yp95_mps2).all())
        True
        """
        return None if self.a_yp95_mps2 is None else 6.0 * self.a_yp95_mps2

    def worst_position(self) -> np.ndarray:
        """Each car's floor point with the largest W_d RMS.

        Returns
        -------
        ndarray of int, shape (n_speeds, N)
            Indices into the floor points; -1 where the RMS is NaN (an
            unstable speed).

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> r = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce())
        >>> r.positions[r.combined.worst_position()[0, 0]]
        'rear'
        """
        values = self.a_wd_rms_mps2
        finite = np.all(np.isfinite(values), axis=-1)
        return np.where(finite, np.argmax(np.where(np.isfinite(values), values, -np.inf), axis=-1), -1)

    def _to_dict(self, j: int, positions: tuple[str, ...]) -> dict:
        """One car's statistics per speed, JSON-ready (the result's ``to_dict``)."""
        def points(values: np.ndarray) -> dict:
            return {name: values[:, j, p].tolist() for p, name in enumerate(positions)}

        worst = self.worst_position()[:, j]
        out = {"y_rms_m": self.y_rms_m[:, j].tolist(), "alpha_rms_rad": self.alpha_rms_rad[:, j].tolist(),
               "roll_rms_rad": None if self.roll_rms_rad is None else self.roll_rms_rad[:, j].tolist(),
               "secondary_stroke_rms_m": {"front": self.stroke_rms_m[:, j, 0].tolist(),
                                          "rear": self.stroke_rms_m[:, j, 1].tolist()},
               "accel_rms_mps2": points(self.accel_rms_mps2), "a_wd_rms_mps2": points(self.a_wd_rms_mps2),
               "wz": points(self.wz),
               "worst_position": [positions[p] if p >= 0 else None for p in worst],
               "a_wd_rms_worst_mps2": np.max(self.a_wd_rms_mps2[:, j], axis=1).tolist(),
               "wz_worst": np.max(self.wz[:, j], axis=1).tolist(),
               "wz_class": list(sperling_comfort_class(np.max(self.wz[:, j], axis=1)))}
        n_mv = self.n_mv_lateral
        if self.a_yp95_mps2 is not None and n_mv is not None:
            out["a_yp95_mps2"] = points(self.a_yp95_mps2)
            out["n_mv_lateral"] = points(n_mv)
            out["n_mv_class"] = {name: list(en12299_comfort_class(n_mv[:, j, p]))
                                 for p, name in enumerate(positions)}
        return out


@dataclass(frozen=True)
class RideResponse:
    """A train's random response, per source and combined.

    ``combined`` holds the statistics of the sum of every source's PSD
    (independent sources add in PSD, so every mean square of it is the sum
    of the sources'; Wz, a power of a weighted mean square, is not);
    ``by_source`` each source's alone, by name (`sources`). Every source
    and the sum are on the same grid at each speed.

    Attributes
    ----------
    speeds_mps : ndarray
        Train speeds U, m/s.
    sources : tuple of str
        The sources' names, in the order given.
    source_labels : tuple of str
        Their legend texts.
    positions : tuple of str
        The floor points (`trainss.plant.FLOOR_POINTS`).
    position_zeta_m : ndarray
        Their zeta along each car from its centre, m, (n_positions, N).
    combined : RideStatistics
        The sum of the sources.
    by_source : mapping of str to RideStatistics
        Each source alone.
    band_hz : ndarray
        The band each speed's grid spans, Hz, (n_speeds, 2).
    grid : str
        ``"modal"`` (built around the modes at each speed) or ``"given"``.
    grid_points : ndarray
        Frequencies at each speed.
    grid_change : ndarray
        Largest relative change of any RMS (every source and the sum) when
        every other grid point is dropped, at each speed.
    spectral_abscissa : ndarray
        Largest real part of the plant's eigenvalues at each speed, 1/s.
    stable : ndarray
        True where every eigenvalue decays, so that a stationary response
        exists.
    clearance_m : float
        Tunnel clearance R* - a, m.
    wz_method : str
        How Wz was computed (`trainss.sperling_wz`: ``"classic"`` or
        ``"spectral"``).
    wz_resolution_hz : float or None
        The classic method's line spacing, Hz.
    warnings : tuple of str
        Where the linear model leaves its range, and unstable speeds.
    psd_f_hz : ndarray or None
        Frequencies of the kept PSDs, Hz, (n_speeds, n_f), NaN-padded.

    Examples
    --------
    >>> from trainss import BuffetingForce, TrackIrregularity, preset, ride_response
    >>> r = ride_response(preset("hs-bogie", n_cars=2), [BuffetingForce(), TrackIrregularity("german-low")])
    >>> r.sources, r.combined.a_wd_rms_mps2.shape
    (('buffeting', 'track'), (1, 2, 3))
    """

    speeds_mps: np.ndarray
    sources: tuple[str, ...]
    source_labels: tuple[str, ...]
    positions: tuple[str, ...]
    position_zeta_m: np.ndarray
    combined: RideStatistics
    by_source: Mapping[str, RideStatistics]
    band_hz: np.ndarray
    grid: str
    grid_points: np.ndarray
    grid_change: np.ndarray
    spectral_abscissa: np.ndarray
    stable: np.ndarray
    clearance_m: float
    wz_method: str = "classic"
    wz_resolution_hz: float | None = SPERLING_RESOLUTION_HZ
    warnings: tuple[str, ...] = ()
    psd_f_hz: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_cars(self) -> int:
        """Number of cars."""
        return self.combined.y_rms_m.shape[1]

    def statistics(self, source: str = COMBINED) -> RideStatistics:
        """One source's statistics, or the sum's (``"combined"``).

        Parameters
        ----------
        source : str
            A name of `sources`, or ``"combined"``.

        Returns
        -------
        RideStatistics

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> r = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce())
        >>> bool((r.statistics("buffeting").y_rms_m == r.combined.y_rms_m).all())
        True
        """
        one_of("source", source, (COMBINED,) + self.sources)
        return self.combined if source == COMBINED else self.by_source[source]

    def to_dict(self) -> dict:
        """JSON-ready dict: per car, source and speed (SI).

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> d = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).to_dict()
        >>> sorted(d["cars"][0]), sorted(d["cars"][0]["combined"]["a_wd_rms_mps2"])
        (['buffeting', 'car', 'combined'], ['centre', 'front', 'rear'])
        """
        cars = []
        for j in range(self.n_cars):
            entry = {"car": j + 1, COMBINED: self.combined._to_dict(j, self.positions)}
            for name in self.sources:
                entry[name] = self.by_source[name]._to_dict(j, self.positions)
            cars.append(entry)
        return {"speeds_mps": self.speeds_mps.tolist(), "sources": list(self.sources),
                "source_labels": list(self.source_labels), "positions": list(self.positions),
                "position_zeta_m": self.position_zeta_m.tolist(), "band_hz": self.band_hz.tolist(),
                "grid": self.grid, "grid_points": self.grid_points.tolist(),
                "grid_change": self.grid_change.tolist(), "stable": self.stable.tolist(),
                "clearance_m": self.clearance_m, "wz_method": self.wz_method,
                "wz_resolution_hz": self.wz_resolution_hz, "warnings": list(self.warnings), "cars": cars}

    def to_xarray(self):
        """`xarray.Dataset` over source, speed, car and position.

        The ``source`` coordinate is ``"combined"`` and then the sources.

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> ds = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).to_xarray()
        >>> ds["a_wd_rms"].dims, ds["a_wd_rms"].attrs["units"], ds["source"].values.tolist()
        (('source', 'speed', 'car', 'position'), 'm/s^2', ['combined', 'buffeting'])
        """
        import xarray as xr

        names = (COMBINED,) + self.sources
        stats = [self.statistics(name) for name in names]

        def stacked(attr: str) -> np.ndarray:
            return np.stack([getattr(s, attr) for s in stats])

        scs, scsp = ("source", "speed", "car"), ("source", "speed", "car", "position")
        data = {
            "y_rms": (scs, stacked("y_rms_m"), {"units": "m"}),
            "alpha_rms": (scs, stacked("alpha_rms_rad"), {"units": "rad"}),
            "stroke_rms": (scs + ("end",), stacked("stroke_rms_m"),
                           {"units": "m", "what": "secondary lateral stroke"}),
            "accel_rms": (scsp, stacked("accel_rms_mps2"),
                          {"units": "m/s^2", "what": "body-fixed floor accelerometer (with -g phi)"}),
            "a_wd_rms": (scsp, stacked("a_wd_rms_mps2"), {"units": "m/s^2", "weighting": "ISO 2631-1 W_d"}),
            "wz": (scsp, stacked("wz"), {"units": "1", "index": f"Sperling Wz, lateral, {self.wz_method}"}),
            "zeta": (("position", "car"), self.position_zeta_m, {"units": "m"}),
            "band": (("speed", "edge"), self.band_hz, {"units": "Hz"}),
            "grid_points": (("speed",), self.grid_points, {"units": "1"}),
            "grid_change": (("speed",), self.grid_change, {"units": "1"}),
            "spectral_abscissa": (("speed",), self.spectral_abscissa, {"units": "1/s"}),
        }
        if self.combined.a_yp95_mps2 is not None:
            data["a_yp95"] = (scsp, stacked("a_yp95_mps2"), {"units": "m/s^2", "index": "EN 12299 a_YP95, W_d"})
            data["n_mv_lateral"] = (scsp, 6.0 * stacked("a_yp95_mps2"), {"units": "1", "index": "6 a_YP95"})
        if self.combined.roll_rms_rad is not None:
            data["roll_rms"] = (scs, stacked("roll_rms_rad"), {"units": "rad"})
        coords = {"source": list(names), "speed": ("speed", self.speeds_mps, {"units": "m/s"}),
                  "car": np.arange(1, self.n_cars + 1), "position": list(self.positions),
                  "end": ["front", "rear"], "edge": ["low", "high"]}
        if self.psd_f_hz is not None:
            data["f"] = (("speed", "frequency"), self.psd_f_hz, {"units": "Hz", "padding": "NaN"})
            data["psd_y"] = (scs + ("frequency",), stacked("psd_y"), {"units": "m^2/Hz"})
            data["psd_stroke"] = (scs + ("end", "frequency"), stacked("psd_stroke"), {"units": "m^2/Hz"})
            data["psd_accel"] = (scsp + ("frequency",), stacked("psd_accel"), {"units": "(m/s^2)^2/Hz"})
        return xr.Dataset(data, coords=coords, attrs={
            "grid": self.grid, "clearance_m": self.clearance_m, "psd": "one-sided",
            "source_labels": "; ".join(self.source_labels), "warnings": "; ".join(self.warnings)})

    def plot(self, kind: str = "cars", *, ax=None, quantity: str = "a_wd", car: int | None = None,
             position: str | None = None, speed_index: int | None = None) -> control.ControlPlot:
        """Each source's and the combined response, drawn.

        Parameters
        ----------
        kind : {"cars", "speeds", "psd"}
            ``"cars"``: ``quantity`` versus car at one speed; ``"speeds"``:
            versus speed for one car; ``"psd"``: the floor acceleration PSD
            of one car at one speed. One line per source and one for the sum.
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).
        quantity : {"a_wd", "a_yp95", "n_mv", "wz", "accel", "y", "roll", "stroke"}
            What ``"cars"`` and ``"speeds"`` draw.
        car : int, optional
            The car of ``"speeds"`` and ``"psd"`` (default the one with the
            largest combined W_d RMS).
        position : str, optional
            Floor point (default each car's worst under the combined response).
        speed_index : int, optional
            Index into ``speeds_mps`` for ``"cars"`` and ``"psd"`` (default the
            last).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_ride_response`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> r = ride_response(preset("sakuma2008-table2", n_cars=3), BuffetingForce())
        >>> [line.get_label() for line in r.plot().lines[0, 0]]
        ['combined', 'buffeting (frozen, C_E = 0.06)']
        """
        return plot_ride_response(self, kind, ax=ax, quantity=quantity, car=car, position=position,
                                  speed_index=speed_index)

