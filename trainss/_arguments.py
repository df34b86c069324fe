"""Type checks of the arguments every module takes (the train, the force, term groups).

Each raises `trainss.InputTypeError` naming the argument and what it must be, so a
wrong type never surfaces as an ``AttributeError`` from deep inside the code.
"""

from __future__ import annotations

from typing import Any

from .errors import InputTypeError
from .parameters import TrainParameters

__all__ = ["check_instance", "check_params"]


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
    """
    return check_instance(name, value, TrainParameters,
                          "build one with trainss.preset(...) or trainss.TrainParameters(...)")
