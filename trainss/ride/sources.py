"""The ride response's random sources: the interface (`RandomSource`) and the buffeting field as one."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._arguments import check_params
from ..buffeting import BuffetingForce, force_csd
from ..buffeting.forces import frozen_factor
from ..errors import InputTypeError
from ..parameters import TrainParameters
from ._factor import spectral_factor
from ._grid import LOG_STEP

__all__ = ["RandomSource", "BuffetingSource"]


class RandomSource(abc.ABC):
    """A stationary random source driving one input group.

    The interface `ride_response` takes: any object with an ``input_group``
    and the methods ``band_hz`` and ``input_csd`` is a source (a class that
    has them counts as a subclass; no need to inherit), and independent
    sources add in PSD. `trainss.TrackIrregularity` is one;
    `BuffetingSource` makes `trainss.BuffetingForce` one.

    Attributes
    ----------
    input_group : str
        The `trainss.plant` input group it drives (``"forces"``,
        ``"track"``, ...).

    Notes
    -----
    Optional members, with ``params`` the train at its speed U:

    - ``input_factor(params, f_hz) -> ndarray (n_f, n_in, rank)``: L with
      L L^H = ``input_csd`` (cheaper; without it the CSD is factored);
    - ``grid_spacing(params, f_hz) -> ndarray``: the largest grid step (Hz)
      its spectrum allows at each frequency (inf: no limit);
    - ``frequency_points(params) -> ndarray``: frequencies (Hz) the grid
      must hold (a table's points);
    - ``name`` and ``label`` (str): its key in the result and its legend.

    Examples
    --------
    >>> from trainss import BuffetingForce, TrackIrregularity
    >>> from trainss.ride import BuffetingSource, RandomSource
    >>> isinstance(TrackIrregularity(), RandomSource), isinstance(BuffetingSource(BuffetingForce()), RandomSource)
    (True, True)
    """

    input_group: ClassVar[str]

    @classmethod
    def __subclasshook__(cls, other: type) -> bool:
        if cls is RandomSource:
            members = ("input_group", "band_hz", "input_csd")
            if all(any(name in vars(base) for base in other.__mro__) for name in members):
                return True
        return NotImplemented

    @abc.abstractmethod
    def band_hz(self, params: TrainParameters) -> tuple[float, float]:
        """The frequencies (Hz) the source occupies at the train's speed.

        The response's grid covers them. The method checks the source
        against the train first (a `trainss.InputError` when it cannot act
        on it).

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U.

        Returns
        -------
        tuple of float
            (f_low, f_high), 0 < f_low < f_high < inf.

        Examples
        --------
        >>> from trainss import TrackIrregularity, preset
        >>> [round(f, 2) for f in TrackIrregularity(wavelengths_m=(1.0, 100.0)).band_hz(preset("hs-bogie"))]
        [0.83, 83.33]
        """

    @abc.abstractmethod
    def input_csd(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """One-sided cross-spectral matrix of the inputs it drives.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U.
        f_hz : array_like
            Frequencies, Hz.

        Returns
        -------
        ndarray, shape (n_f, n_in, n_in)
            Hermitian positive semidefinite in its last two axes; in the
            plant's input order and SI units.

        Examples
        --------
        >>> from trainss import TrackIrregularity, preset
        >>> TrackIrregularity().input_csd(preset("hs-bogie", n_cars=1), [1.0]).shape
        (1, 8, 8)
        """


@dataclass(frozen=True)
class BuffetingSource(RandomSource):
    """The buffeting field as a source of the ``"forces"`` inputs.

    The generalized forces ``Fy[j]``, ``Mz[j]`` of every car have the
    cross-spectral matrix `trainss.force_csd`; `ride_response` wraps a
    `trainss.BuffetingForce` in this by itself.

    Parameters
    ----------
    force : BuffetingForce
        The field.

    Examples
    --------
    >>> from trainss import BuffetingForce, preset
    >>> from trainss.ride import BuffetingSource
    >>> source = BuffetingSource(BuffetingForce())
    >>> source.input_factor(preset("sakuma2008-table2"), [2.0, 3.0]).shape   # rank one: a frozen field
    (2, 10, 1)
    """

    force: BuffetingForce = field(default_factory=BuffetingForce)

    input_group: ClassVar[str] = "forces"
    name: ClassVar[str] = "buffeting"

    def __post_init__(self) -> None:
        if not isinstance(self.force, BuffetingForce):
            raise InputTypeError(f"force = {self.force!r} is not a trainss.BuffetingForce")

    @property
    def label(self) -> str:
        """Legend text: the field's coherence and force coefficient.

        Examples
        --------
        >>> from trainss import BuffetingForce
        >>> from trainss.ride import BuffetingSource
        >>> BuffetingSource(BuffetingForce()).label
        'buffeting (frozen, C_E = 0.06)'
        """
        return f"buffeting ({self.force.coherence}, C_E = {self.force.C_E:g})"

    def band_hz(self, params: TrainParameters) -> tuple[float, float]:
        """The field's band at the train's speed, Hz.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.

        Returns
        -------
        tuple of float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> [round(f, 3) for f in BuffetingSource(BuffetingForce()).band_hz(preset("sakuma2008-table2"))]
        [0.391, 21.353]
        """
        check_params(params)
        return self.force.band_hz(params)

    def grid_spacing(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """The largest grid step (Hz) the field allows at each f.

        Within its band, a step in ln f of at most 0.02 and an eighth of the
        log-normal band's width s (0.02 for a table); unlimited outside.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray
            Same shape as ``f_hz``; inf outside the band.

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> narrow = BuffetingSource(BuffetingForce(log_width=0.08))
        >>> narrow.grid_spacing(preset("sakuma2008-table2"), [2.89, 100.0]).round(4).tolist()
        [0.0289, inf]
        """
        lo, hi = self.band_hz(params)
        f = np.asarray(f_hz, dtype=float)
        step = LOG_STEP if self.force.is_tabulated else min(LOG_STEP, self.force.log_width / 8)
        return np.where((f >= lo) & (f <= hi), step * f, np.inf)

    def frequency_points(self, params: TrainParameters) -> np.ndarray:
        """A table's frequencies at the train's speed, Hz.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> table = BuffetingSource(BuffetingForce(table_f_hz=[1.0, 3.0], table_psd=[2.0, 2.0]))
        >>> table.frequency_points(preset("sakuma2008-table2")).tolist()
        [1.0, 3.0]
        """
        self.band_hz(params)
        if not self.force.is_tabulated:
            return np.zeros(0)
        return np.asarray(self.force.table_f_hz) * self.force.similarity_scale(params)

    def input_csd(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """`trainss.force_csd`: the generalized forces' CSD.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (> 0).

        Returns
        -------
        ndarray, complex

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> BuffetingSource(BuffetingForce()).input_csd(preset("sakuma2008-table2", n_cars=2), [2.0]).shape
        (1, 4, 4)
        """
        return force_csd(params, self.force, f_hz)

    def input_factor(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """L with L L^H = `input_csd`, (n_f, 2N, rank).

        Rank one for the frozen field without a wake load (sqrt(S) P, no CSD
        formed: `trainss.force_csd`); otherwise the CSD's factor (its
        largest column, scaled, where that is of rank one, else its
        eigenvectors, scaled).

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (> 0).

        Returns
        -------
        ndarray, complex

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> corcos = BuffetingSource(BuffetingForce(coherence="corcos", kappa=1.0))
        >>> corcos.input_factor(preset("sakuma2008-table2", n_cars=2), [2.0, 3.0]).shape[2] > 1
        True
        """
        factor = frozen_factor(params, self.force, f_hz)
        return spectral_factor(self.input_csd(params, f_hz)) if factor is None else factor

