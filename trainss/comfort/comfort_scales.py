"""The words of the two comfort scales (`en12299_comfort_class`, `sperling_comfort_class`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import float_array
from ..errors import InputError

__all__ = ["EN12299_COMFORT_SCALE", "SPERLING_COMFORT_SCALE", "en12299_comfort_class", "sperling_comfort_class"]


EN12299_COMFORT_SCALE = ((0.0, 1.0, "very comfortable"), (1.0, 2.0, "comfortable"), (2.0, 4.0, "medium"),
                         (4.0, 5.0, "uncomfortable"), (5.0, math.inf, "very uncomfortable"))
"""EN 12299's scale of the mean comfort index N_MV: (from, below, words)."""

SPERLING_COMFORT_SCALE = ((0.0, 1.0, "below just noticeable"), (1.0, 2.0, "just noticeable"),
                          (2.0, 2.5, "clearly noticeable"), (2.5, 3.0, "more pronounced but not unpleasant"),
                          (3.0, 3.25, "strong, irregular, but still tolerable"), (3.25, 3.5, "very irregular"),
                          (3.5, 4.0, "extremely irregular, unpleasant"),
                          (4.0, math.inf, "extremely unpleasant, prolonged exposure harmful"))
"""Sperling's comfort scale, each published value the lower edge of its band: (from, below, words)."""


# ---- comfort scales --------------------------------------------------------------------------------
def _scale_words(name: str, values: Any, scale: tuple) -> Any:
    """The words of ``scale`` for each value (None for NaN): a str for a number, else an object array."""
    array = float_array(name, values)
    if np.any(array < 0) or np.any(np.isinf(array)):
        bad = array[(array < 0) | np.isinf(array)].flat[0]
        raise InputError(f"{name} = {float(bad)!r} is out of range; allowed range [0, inf) (or NaN: no value)")
    edges = np.array([low for low, _, _ in scale[1:]])
    words = np.array([w for _, _, w in scale] + [None], dtype=object)
    index = np.where(np.isnan(array), len(scale), np.searchsorted(edges, np.nan_to_num(array), side="right"))
    return words[int(index)] if array.ndim == 0 else words[index]


def en12299_comfort_class(n_mv: Any) -> Any:
    """EN 12299's words for a mean comfort index N_MV.

    N_MV < 1 very comfortable, 1-2 comfortable, 2-4 medium, 4-5 uncomfortable,
    >= 5 very uncomfortable (`EN12299_COMFORT_SCALE`).

    Parameters
    ----------
    n_mv : float or array_like
        N_MV (>= 0; NaN gives None).

    Returns
    -------
    str, None, or ndarray of object
        A str for a number, an array of str (None where NaN) for an array.

    Examples
    --------
    >>> from trainss import en12299_comfort_class
    >>> en12299_comfort_class(1.7), en12299_comfort_class([0.5, 4.0]).tolist()
    ('comfortable', ['very comfortable', 'uncomfortable'])
    """
    return _scale_words("n_mv", n_mv, EN12299_COMFORT_SCALE)


def sperling_comfort_class(wz: Any) -> Any:
    """Sperling's words for a ride index Wz (comfort scale).

    Sperling's scale names points: 1 just noticeable, 2 clearly noticeable,
    2.5 more pronounced but not unpleasant, 3 strong, irregular, but still
    tolerable, 3.25 very irregular, 3.5 extremely irregular, unpleasant, 4
    extremely unpleasant, prolonged exposure harmful; each point is taken as
    the lower edge of its band (`SPERLING_COMFORT_SCALE`).

    Parameters
    ----------
    wz : float or array_like
        Wz (>= 0; NaN gives None).

    Returns
    -------
    str, None, or ndarray of object

    Examples
    --------
    >>> from trainss import sperling_comfort_class
    >>> sperling_comfort_class(2.26)
    'clearly noticeable'
    """
    return _scale_words("wz", wz, SPERLING_COMFORT_SCALE)
