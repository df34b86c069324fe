"""The error types of trainss: bad input, work too large, and runs that failed.

Every check of a public function's input raises `InputError` (a `ValueError`)
or `InputTypeError` (also a `TypeError`), naming the argument, its value and
what is allowed, before any work is done. Work too large for the machine is
refused up front with `TooLargeError` (an `InputError`). A run that fails for
a reason outside the input (a lost cluster, a killed worker, a damaged
checkpoint, an output another run holds, a damper design without a stable
optimum: `DesignError`) raises `RunError` with one line that says what
happened and what to do.

The command line follows the same split: `InputError` exits with status 2 and
one line on stderr, `RunError` with status 1 and one line; anything else is a
bug in trainss and exits with status 1 and its traceback.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["InputError", "InputTypeError", "TooLargeError", "RunError", "DesignError"]


class InputError(ValueError):
    """An argument out of its allowed range or otherwise invalid.

    Examples
    --------
    >>> from trainss import InputError, TrainParameters
    >>> try:
    ...     TrainParameters(beta=2.0)
    ... except InputError as exc:
    ...     print(exc)
    beta = 2.0 is out of range; allowed range [0, 1]
    """


class InputTypeError(InputError, TypeError):
    """An argument of the wrong type (also a `TypeError`).

    Examples
    --------
    >>> from trainss import InputTypeError, modes
    >>> try:
    ...     modes(None)
    ... except InputTypeError as exc:
    ...     print(exc)
    params = None is not a TrainParameters; build one with trainss.preset(...) or trainss.TrainParameters(...)
    """


class TooLargeError(InputError):
    """Work that would not fit this machine, refused before it starts.

    The message names the size, the limit and how to raise the limit
    (``--max-memory`` or ``TRAINSS_MAX_MEMORY``; see the README).

    Examples
    --------
    >>> from trainss import TooLargeError, TrainParameters
    >>> try:
    ...     TrainParameters(n_cars=1e300)
    ... except TooLargeError as exc:
    ...     print(exc)
    n_cars = 1e+300 is out of range; allowed range: integers 1..1000000 (a longer train does not fit any machine this code runs on)
    """  # noqa: E501 - a doctest's output: the message is one line


class RunError(RuntimeError):
    """A run that failed for a reason outside its input.

    The message says what happened and what to do.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from trainss import RunError, preset, stability_map
    >>> out = Path(tempfile.mkdtemp()) / "map.nc"
    >>> _ = out.with_name("map.nc.lock").write_text(
    ...     '{"pid": 1, "host": "elsewhere", "token": "0", "started": "2026-01-01T00:00:00+00:00"}')
    >>> try:
    ...     stability_map(preset("sakuma2008-table2", n_cars=1), {"U": [0.0, 10.0]}, out=out, progress=False)
    ... except RunError as exc:
    ...     print(str(exc).split(";")[0])
    /.../map.nc is locked by a run on another host (trainss, pid 1 on elsewhere, started 2026-01-01T00:00:00+00:00)
    """


class DesignError(RunError):
    """No start of the damper design gave an accepted, stable optimum.

    A `RunError`: the command line prints its one line and exits with
    status 1. ``statuses`` holds one status per start: IPOPT's return status,
    or ``"stability margin violated"`` when the cutting planes did not
    restore it.

    Parameters
    ----------
    message : str
        What failed.
    statuses : sequence of str
        One status per start, as above.

    Examples
    --------
    >>> from trainss import DesignError, TravellingForce, design_dampers, preset
    >>> try:
    ...     design_dampers(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
    ...                    ["c_f"], speeds=[34.0, 36.0], starts=1, max_iter=1)
    ... except DesignError as exc:
    ...     exc.statuses
    ('Maximum_Iterations_Exceeded',)
    """

    def __init__(self, message: str, statuses: Sequence[str]):
        super().__init__(message)
        self.statuses = tuple(statuses)
