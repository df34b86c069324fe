"""Input checks shared by the modules: one check per kind of input.

Every check takes the argument's name first, returns the value in canonical
form (a float, an int or a float ndarray) and raises before any work is done:
``TypeError`` when the value is not of the right kind at all (a string where a
number is wanted), ``ValueError`` when it is of the kind but outside its
allowed range. Both messages name the argument, its value and the range.

No check reorders or drops values. The kinds of arrays and their checks:

- evaluation points, each giving its own result (k, omega, wavelengths):
  `real_points`, order and repeats kept; `force_speeds` is the kind for the
  speeds V_E > 0 of a travelling force;
- grids that a result is built along: `increasing_grid` (strictly increasing,
  e.g. times, a design grid of force speeds), `monotonic_grid` (strictly
  increasing or decreasing, e.g. loci parameters and stability-map axes);
  `speed_scan` is the train-speed grid that onsets are scanned along
  (strictly monotonic, returned in ascending order);
- `time_grid` (output times of a response from rest), `equally_spaced_times`;
- arrays of any shape: `finite_values`, `nonnegative_values` (both through
  `float_array`, the one conversion that refuses strings, mappings and complex
  values with an `InputTypeError`).

Scalars: `real_scalar` (an interval, open or closed at either end),
`positive_int` (counts), `car_index` (and `car_list`, distinct cars), `one_of` (a choice among
names), `parameter_field` (a `TrainParameters` field name). Term
groups are checked by `trainss.model.resolve_terms`, the model's own list.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import InputError, InputTypeError

__all__ = ["outside", "real_scalar", "positive_int", "car_index", "car_list", "one_of", "parameter_field",
           "real_points",
           "force_speeds",
           "increasing_grid",
           "monotonic_grid", "speed_scan", "float_array", "finite_values", "nonnegative_values",
           "equally_spaced_times", "time_grid"]

_REAL_TYPES = (int, float, np.integer, np.floating)


def _interval(low: float, high: float, low_open: bool, high_open: bool) -> str:
    left = "(" if low_open or low == -math.inf else "["
    right = ")" if high_open or high == math.inf else "]"
    return f"{left}{low:g}, {high:g}{right}"


def _allowed(low: float, high: float, low_open: bool, high_open: bool, unit: str) -> str:
    return f"allowed range {_interval(low, high, low_open, high_open)}{' ' + unit if unit else ''}"


def outside(value: Any, low: float, high: float, low_open: bool = False, high_open: bool = False) -> Any:
    """True where ``value`` lies outside [low, high] (open ends as flagged).

    The one interval test of the package's checks (`real_scalar`,
    `real_points` and the fields of `trainss.TrainParameters`, which word
    their messages their own way).

    Parameters
    ----------
    value : float or ndarray
        The number(s) (not NaN); an array gives an array of bool.
    low, high : float
        Ends of the interval.
    low_open, high_open : bool
        Exclude ``low`` (``high``) itself.

    Returns
    -------
    bool or ndarray of bool

    Examples
    --------
    >>> from trainss._checks import outside
    >>> outside(0.0, 0.0, 1.0), outside(0.0, 0.0, 1.0, low_open=True)
    (False, True)
    """
    return (value <= low if low_open else value < low) | (value >= high if high_open else value > high)


def _first_flagged(name: str, array: np.ndarray, flagged: np.ndarray) -> str | None:
    """``name[i, ...] = value`` of the first flagged element of ``array``, or None when none is."""
    if not np.any(flagged):
        return None
    index = np.unravel_index(int(np.argmax(flagged)), array.shape)
    return f"{name}[{', '.join(str(int(i)) for i in index)}] = {float(array[index])!r}"


def real_scalar(name: str, value: Any, *, low: float = -math.inf, high: float = math.inf,
                low_open: bool = False, high_open: bool = False, unit: str = "",
                allow_inf: bool = False) -> float:
    """``value`` as a float in the interval [low, high] (open ends as flagged).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : int, float or 0-d numeric array
        The value to check (``bool`` is not a number here).
    low, high : float
        Ends of the allowed interval.
    low_open, high_open : bool
        Exclude ``low`` (``high``) itself.
    unit : str
        Unit shown after the interval in the message.
    allow_inf : bool
        Accept +-inf when the interval contains it.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        If ``value`` is not a real number.
    ValueError
        If it is NaN or outside the interval.

    Examples
    --------
    >>> from trainss._checks import real_scalar
    >>> real_scalar("kappa", 2, low=0, low_open=True)
    2.0
    >>> real_scalar("kappa", 0.0, low=0, low_open=True)
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: kappa = 0.0 is out of range; allowed range (0, inf)
    """
    where = _allowed(low, high, low_open, high_open, unit)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, _REAL_TYPES):
        raise InputTypeError(f"{name} = {value!r} is not a real number; {where}")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise InputError(f"{name} = {value!r} is out of range; {where}")
    if outside(value, low, high, low_open, high_open):
        raise InputError(f"{name} = {value!r} is out of range; {where}")
    return value


def positive_int(name: str, value: Any, minimum: int = 1, maximum: int | None = None) -> int:
    """``value`` as an int in minimum..maximum (a count or an index).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : int
        The value to check; a float, even 3.0, is not an integer here.
    minimum : int
        Smallest allowed value.
    maximum : int, optional
        Largest allowed value (no limit by default).

    Returns
    -------
    int

    Raises
    ------
    TypeError
        If ``value`` is not a number (or is a ``bool``).
    ValueError
        If it is not an integer or is outside minimum..maximum.

    Examples
    --------
    >>> from trainss._checks import positive_int
    >>> positive_int("n_points", 8, minimum=2)
    8
    >>> positive_int("count", 2.5)
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: count = 2.5 is out of range; allowed range: integers >= 1
    """
    allowed = (f"allowed range: integers >= {minimum}" if maximum is None
               else f"allowed range: integers {minimum}..{maximum}")
    if isinstance(value, bool) or not isinstance(value, _REAL_TYPES):
        raise InputTypeError(f"{name} = {value!r} is not a number; {allowed}")
    if not isinstance(value, (int, np.integer)) or value < minimum \
            or (maximum is not None and value > maximum):
        raise InputError(f"{name} = {value!r} is out of range; {allowed}")
    return int(value)


def car_index(name: str, value: Any, n_cars: int) -> int:
    """A car number j = 1..N (cars are numbered from the head).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : int
        The car number.
    n_cars : int
        Number of cars N of the train.

    Returns
    -------
    int

    Examples
    --------
    >>> from trainss._checks import car_index
    >>> car_index("car", 3, 5)
    3
    >>> car_index("car", 6, 5)
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: car = 6 is out of range; allowed range: integers 1..5
    """
    return positive_int(name, value, 1, n_cars)


def one_of(name: str, value: Any, choices: Sequence[str]) -> str:
    """``value`` if it is one of ``choices``.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : str
        The value to check.
    choices : sequence of str
        The valid values.

    Returns
    -------
    str

    Examples
    --------
    >>> from trainss._checks import one_of
    >>> one_of("method", "rk4", ("exact", "rk4"))
    'rk4'
    >>> one_of("method", "euler", ("exact", "rk4"))
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: method = 'euler' is not valid; choose from ('exact', 'rk4')
    """
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{name} = {value!r} is not valid; choose from {tuple(choices)}")
    return value


def parameter_field(name: str, value: Any, fields: Sequence[str]) -> str:
    """``value`` if it names a `TrainParameters` field.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : str
        The field name to check.
    fields : sequence of str
        The valid names (`TrainParameters.field_names`).

    Returns
    -------
    str

    Examples
    --------
    >>> from trainss._checks import parameter_field
    >>> parameter_field("parameter", "k_spring", ("k_f", "k_b"))
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: parameter = 'k_spring' is not a TrainParameters field; valid fields: k_f, k_b
    """
    if not isinstance(value, str) or value not in fields:
        raise InputError(f"{name} = {value!r} is not a TrainParameters field; valid fields: {', '.join(fields)}")
    return value


def real_points(name: str, values: Any, *, low: float = -math.inf, high: float = math.inf,
                low_open: bool = False, high_open: bool = False, unit: str = "",
                min_size: int = 1) -> np.ndarray:
    """A number or 1-D array of finite real values in an interval, as floats.

    The points keep their order and repeats: each gives its own result.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        A number or a 1-D sequence of numbers.
    low, high : float
        Ends of the allowed interval.
    low_open, high_open : bool
        Exclude ``low`` (``high``) itself.
    unit : str
        Unit shown after the interval in the message.
    min_size : int
        Fewest values accepted.

    Returns
    -------
    ndarray, shape (n,), float

    Raises
    ------
    TypeError
        If ``values`` are not numbers.
    ValueError
        If they are complex, not 1-D, too few, not finite or outside the interval.

    Examples
    --------
    >>> from trainss._checks import real_points
    >>> real_points("omega", [3.0, 1.0, 3.0]).tolist()
    [3.0, 1.0, 3.0]
    >>> real_points("wavelengths", [30.0, -1.0], low=0, low_open=True, unit="m")
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: wavelengths[1] = -1.0 is out of range; allowed range (0, inf) m
    """
    where = _allowed(low, high, low_open, high_open, unit)
    array = np.asarray(values)
    if np.iscomplexobj(array):
        raise InputError(f"{name} must be real; got complex values; {where}")
    odd = _not_a_number(values)
    if odd is not None:
        raise InputTypeError(f"{name} = {values!r:.80} is not an array of numbers: it holds {odd!r:.40} (numbers "
                             f"only; True/False and strings are not numbers here); {where}")
    try:
        array = np.atleast_1d(array.astype(float))
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} = {values!r} is not an array of numbers; {where}") from None
    if array.ndim != 1:
        raise InputError(f"{name} must be a number or a 1-D array; got shape {array.shape}")
    if array.size < min_size:
        wanted = "a non-empty 1-D array" if min_size == 1 else f"at least {min_size} values"
        raise InputError(f"{name} has {array.size} value(s); give {wanted}, {where}"
                         if array.size else f"{name} is empty; give {wanted}, {where}")
    first = _first_flagged(name, array, ~np.isfinite(array))
    if first:
        raise InputError(f"{first} is not finite; {where}")
    first = _first_flagged(name, array, outside(array, low, high, low_open, high_open))
    if first:
        raise InputError(f"{first} is out of range; {where}")
    return array


def force_speeds(name: str, values: Any) -> np.ndarray:
    """Speeds V_E > 0 (m/s) of a travelling force, each giving its own result.

    `real_points` in (0, inf) m/s: order and repeats kept.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        The speeds, m/s.

    Returns
    -------
    ndarray, shape (n,), float

    Examples
    --------
    >>> from trainss._checks import force_speeds
    >>> force_speeds("speeds", [40.0, 30.0]).tolist()
    [40.0, 30.0]
    """
    return real_points(name, values, low=0.0, low_open=True, unit="m/s")


def increasing_grid(name: str, values: Any, *, low: float = 0.0, low_open: bool = False,
                    unit: str = "", min_size: int = 1) -> np.ndarray:
    """A 1-D array of finite, strictly increasing values above ``low``.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        The grid.
    low : float
        Smallest allowed value.
    low_open : bool
        Exclude ``low`` itself.
    unit : str
        Unit shown in the message.
    min_size : int
        Fewest values accepted.

    Returns
    -------
    ndarray, shape (n,), float

    Examples
    --------
    >>> from trainss._checks import increasing_grid
    >>> increasing_grid("f_hz", [0.5, 1.0, 2.0]).tolist()
    [0.5, 1.0, 2.0]
    >>> increasing_grid("f_hz", [1.0, 0.5])
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: f_hz must be strictly increasing; f_hz[1] = 0.5 follows 1.0
    """
    array = real_points(name, values, low=low, low_open=low_open, unit=unit, min_size=min_size)
    with np.errstate(over="ignore", invalid="ignore"):  # huge values of either sign: their order is what counts
        steps = np.diff(array)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise InputError(f"{name} must be strictly increasing; {name}[{i}] = {float(array[i])!r} "
                         f"follows {float(array[i - 1])!r}")
    return array


def monotonic_grid(name: str, values: Any, *, low: float = -math.inf, high: float = math.inf,
                   unit: str = "", integer: bool = False, min_size: int = 1) -> np.ndarray:
    """A 1-D array of finite values, strictly increasing or strictly decreasing.

    The order is kept (a locus or a map axis runs the way it is given).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        The grid.
    low, high : float
        The closed interval the values must lie in.
    unit : str
        Unit shown in the message.
    integer : bool
        Also require whole numbers.
    min_size : int
        Fewest values accepted.

    Returns
    -------
    ndarray, shape (n,), float

    Examples
    --------
    >>> from trainss._checks import monotonic_grid
    >>> monotonic_grid("beta", [0.8, 0.5, 0.2]).tolist()
    [0.8, 0.5, 0.2]
    >>> monotonic_grid("beta", [0.5, 0.4, 0.6])
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: beta = [0.5, 0.4, 0.6] is not strictly monotonic; give strictly increasing or strictly decreasing values
    """  # noqa: E501 - a doctest's output: the message is one line
    array = real_points(name, values, low=low, high=high, unit=unit, min_size=min_size)
    with np.errstate(over="ignore", invalid="ignore"):  # huge values of either sign: their order is what counts
        steps = np.diff(array)
    if array.size > 1 and not (np.all(steps > 0) or np.all(steps < 0)):
        raise InputError(f"{name} = {values!r} is not strictly monotonic; give strictly increasing "
                         "or strictly decreasing values")
    if integer and not np.all(array == np.round(array)):
        raise InputError(f"{name} = {values!r} must be integers")
    return array


def speed_scan(name: str, values: Any, *, min_size: int = 2) -> np.ndarray:
    """Train speeds U >= 0 (m/s) to scan for onsets, in ascending order.

    Strictly increasing or strictly decreasing speeds are accepted; a
    decreasing grid is returned reversed, since an onset is where stability is
    lost as the speed rises.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        The speeds, m/s.
    min_size : int
        Fewest speeds accepted.

    Returns
    -------
    ndarray, shape (n,), float, ascending

    Examples
    --------
    >>> from trainss._checks import speed_scan
    >>> speed_scan("speed_range", [300.0, 200.0, 100.0]).tolist()
    [100.0, 200.0, 300.0]
    """
    return np.sort(monotonic_grid(name, values, low=0.0, unit="m/s", min_size=min_size))


def float_array(name: str, values: Any, *, unit: str = "") -> np.ndarray:
    """``values`` (of any shape) as a float ndarray, or an `InputTypeError` naming them.

    Only the conversion: complex values, strings, mappings and ragged lists
    are refused; the range is the caller's (`finite_values`,
    `nonnegative_values`, `equally_spaced_times`).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        Numbers, of any shape.
    unit : str
        Unit shown in the message.

    Returns
    -------
    ndarray, float

    Examples
    --------
    >>> from trainss._checks import float_array
    >>> float_array("signal", [[1, 2]]).dtype
    dtype('float64')
    >>> float_array("signal", "abc", unit="m/s^2")
    Traceback (most recent call last):
    ...
    trainss.errors.InputTypeError: signal = 'abc' is not an array of real numbers in m/s^2
    """
    what = f"an array of real numbers{' in ' + unit if unit else ''}"
    if isinstance(values, (str, bytes, dict)) or np.iscomplexobj(values):
        raise InputTypeError(f"{name} = {values!r:.80} is not {what}")
    odd = _not_a_number(values)
    if odd is not None:
        raise InputTypeError(f"{name} = {values!r:.80} is not {what}: it holds {odd!r:.40} (numbers only; "
                             "True/False and strings are not numbers here)")
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} = {values!r:.80} is not {what}") from None


def _not_a_number(values: Any) -> Any:
    """The first bool or string among ``values`` (an array or nested sequences), or None.

    numpy converts both to floats (``True`` -> 1.0, ``"2"`` -> 2.0); the scalar checks refuse them,
    so the array checks do too."""
    if isinstance(values, np.ndarray):
        if values.dtype.kind in "bUS":
            return values.ravel()[0] if values.size else values.dtype
        if values.dtype.kind != "O":
            return None
        pending = list(values.ravel())
    else:
        pending = [values]
    while pending:
        item = pending.pop()
        if isinstance(item, (bool, np.bool_, str, bytes)):
            return item
        if isinstance(item, (list, tuple)):
            pending.extend(reversed(item))
        elif isinstance(item, np.ndarray):
            found = _not_a_number(item)
            if found is not None:
                return found
    return None


def finite_values(name: str, values: Any, *, unit: str = "") -> np.ndarray:
    """An array (of any shape) of finite real values, as floats.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        The values.
    unit : str
        Unit shown in the message.

    Returns
    -------
    ndarray, float

    Examples
    --------
    >>> from trainss._checks import finite_values
    >>> finite_values("signal", [0.5, float("inf")], unit="m/s^2")
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: signal[1] = inf is not finite; allowed: finite values in m/s^2
    """
    array = float_array(name, values, unit=unit)
    first = _first_flagged(name, array, ~np.isfinite(array))
    if first:
        raise InputError(f"{first} is not finite; allowed: finite values{' in ' + unit if unit else ''}")
    return array


def nonnegative_values(name: str, values: Any, shape: tuple[int, ...] | None = None,
                       unit: str = "") -> np.ndarray:
    """An array of finite values >= 0 (of ``shape`` when given).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    values : array_like
        The values, of any shape.
    shape : tuple of int, optional
        The shape they must have.
    unit : str
        Unit shown in the message.

    Returns
    -------
    ndarray, float

    Examples
    --------
    >>> from trainss._checks import nonnegative_values
    >>> nonnegative_values("psd", [0.0, 2.0]).tolist()
    [0.0, 2.0]
    >>> nonnegative_values("psd", [1.0, -2.0])
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: psd[1] = -2.0 is out of range; allowed range [0, inf)
    """
    array = float_array(name, values, unit=unit)
    if shape is not None and array.shape != shape:
        raise InputError(f"{name} has shape {array.shape}; expected {shape}")
    first = _first_flagged(name, array, ~np.isfinite(array) | (array < 0))
    if first:
        raise InputError(f"{first} is out of range; allowed range [0, inf){' ' + unit if unit else ''}")
    return array


def equally_spaced_times(name: str, timepts: Any, min_size: int = 2) -> tuple[np.ndarray, float]:
    """Equally spaced, increasing, finite times (s) and their step.

    The steps may differ by 1e-9 of the largest |time| (the round-off of
    ``numpy.linspace`` and of ``numpy.arange``).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    timepts : array_like
        The times, s.
    min_size : int
        Fewest times accepted.

    Returns
    -------
    timepts : ndarray, shape (n,), float
    dt : float
        The step, (t_last - t_first) / (n - 1), s.

    Examples
    --------
    >>> from trainss._checks import equally_spaced_times
    >>> equally_spaced_times("timepts", [0.0, 0.5, 1.0])[1]
    0.5
    """
    timepts = np.atleast_1d(float_array(name, timepts, unit="s"))
    if timepts.ndim != 1 or timepts.size < min_size or not np.all(np.isfinite(timepts)):
        raise InputError(f"{name} has shape {timepts.shape}; expected a finite 1-D array of at "
                         f"least {min_size} times in s")
    steps = np.diff(timepts)
    dt = float((timepts[-1] - timepts[0]) / (timepts.size - 1))
    scale = max(abs(dt), float(np.abs(timepts).max()))
    if not dt > 0 or np.max(np.abs(steps - dt)) > 1e-9 * scale:
        raise InputError(f"{name} must be increasing and equally spaced; steps range from "
                         f"{steps.min()!r} to {steps.max()!r} s")
    return timepts, dt


def time_grid(name: str, timepts: Any, *, equally_spaced: bool = False) -> np.ndarray:
    """Output times t >= 0 (s) of a response from rest at t = 0.

    At least two, strictly increasing, and equally spaced when asked (as
    `equally_spaced_times`).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    timepts : array_like
        The times, s.
    equally_spaced : bool
        Also require equal steps.

    Returns
    -------
    ndarray, shape (n,), float

    Examples
    --------
    >>> from trainss._checks import time_grid
    >>> time_grid("timepts", [0.0, 0.1, 0.3]).tolist()
    [0.0, 0.1, 0.3]
    >>> time_grid("timepts", [-1.0, 0.0])
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: timepts[0] = -1.0 is out of range; allowed range [0, inf) s
    """
    timepts = increasing_grid(name, timepts, low=0.0, unit="s", min_size=2)
    if equally_spaced:
        equally_spaced_times(name, timepts)
    return timepts


def car_list(name: str, value: Any, n_cars: int) -> list[int]:
    """Distinct car numbers 1..N, ascending (``None``: every car).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : iterable of int or None
        The cars.
    n_cars : int
        Number of cars N of the train.

    Returns
    -------
    list of int

    Examples
    --------
    >>> from trainss._checks import car_list
    >>> car_list("actuators", (5, 1), 5)
    [1, 5]
    >>> car_list("actuators", [6], 5)
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: actuators entry = 6 is out of range; allowed range: integers 1..5
    """
    if value is None:
        return list(range(1, n_cars + 1))
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise InputTypeError(f"{name} = {value!r} is not an iterable of car numbers; allowed: integers 1..{n_cars}")
    cars = [car_index(f"{name} entry", car, n_cars) for car in value]
    if not cars or len(set(cars)) != len(cars):
        raise InputError(f"{name} = {value!r} must name at least one car, each once; "
                         f"allowed: integers 1..{n_cars}")
    return sorted(cars)
