"""Type checks of the arguments every module takes (the train, the force, term groups).

Each raises `trainss.InputTypeError` naming the argument and what it must be, so a
wrong type never surfaces as an ``AttributeError`` from deep inside the code.
"""

from __future__ import annotations

from typing import Any

from .errors import InputError, InputTypeError
from .parameters import BogieTrainParameters, TrainParameters

__all__ = ["check_instance", "check_params", "check_paper_car"]


def check_instance(name: str, value: Any, kind: type | tuple[type, ...], hint: str = "") -> Any:
    """``value`` if it is a ``kind``, else `trainss.InputTypeError` naming ``name``.

    Examples
    --------
    >>> from trainss._arguments import check_instance
    >>> check_instance("count", 3, int)
    3
    >>> check_instance("count", "3", int)
    Traceback (most recent call last):
    ...
    trainss.errors.InputTypeError: count = '3' is not a int
    """
    if not isinstance(value, kind):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        raise InputTypeError(f"{name} = {value!r} is not a {names}{'; ' + hint if hint else ''}")
    return value


def check_params(value: Any, name: str = "params") -> TrainParameters:
    """``value`` if it is a `trainss.TrainParameters`, else `trainss.InputTypeError`.

    Examples
    --------
    >>> from trainss._arguments import check_params
    >>> check_params("sakuma2008-table2")
    Traceback (most recent call last):
    ...
    trainss.errors.InputTypeError: params = 'sakuma2008-table2' is not a TrainParameters; build one with trainss.preset(...) or trainss.TrainParameters(...)
    """  # noqa: E501 - a doctest's output: the message is one line
    return check_instance(name, value, TrainParameters,
                          "build one with trainss.preset(...) or trainss.TrainParameters(...)")


def check_paper_car(params: TrainParameters, what: str, reason: str = "") -> TrainParameters:
    """``params`` if it is the paper's car, else `trainss.InputError`: ``what`` is not yet for bogie trains.

    For the analyses that still assume the paper's two coordinates per car
    (y, alpha), which would give wrong numbers for a
    `trainss.BogieTrainParameters` train; ``reason`` says why, in a few words.

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss._arguments import check_paper_car
    >>> check_paper_car(BogieTrainParameters(), "design_band", "its frequency band is the paper car's free waves")
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: design_band is not yet available for BogieTrainParameters (its frequency band is the paper car's free waves); it takes the paper's car, a TrainParameters
    """  # noqa: E501 - a doctest's output: the message is one line
    check_params(params)
    if isinstance(params, BogieTrainParameters):
        because = f" ({reason})" if reason else ""
        raise InputError(f"{what} is not yet available for BogieTrainParameters{because}; it takes the paper's "
                         "car, a TrainParameters")
    return params
