"""Size limits: estimate the memory of a job before it starts, and refuse what cannot fit.

Every estimate here is an upper bound measured on this code (peak resident memory
over the job, with margin), so a job that passes the check runs and one that fails
it would have died of a ``MemoryError`` or pushed the machine into swap.

The limit is half of this machine's physical memory, or the size in the
environment variable ``TRAINSS_MAX_MEMORY`` (bytes, or with a suffix: ``500M``,
``64G``, ``1.5T``; ``none`` switches the check off), or the command line's
``--max-memory SIZE``. A refused job raises `trainss.TooLargeError` naming the
job, its size and the limit, before any of the work is done.

Independent of memory, a train has at most `MAX_CARS` cars, a command-line
range ``START:STOP:STEP`` at most `MAX_GRID_POINTS` points, the H2 objective
of a damper design and a partially coherent buffeting field at most `H2_MAX_CARS`
and `CORCOS_MAX_CARS` cars (`require_cars`), the buffeting response its own
counts (`BUFFETING_GRID_POINTS` frequencies a speed, `BUFFETING_RECORD_VALUES`
values of a realisation; `require_count` refuses a count beyond its limit), and an
active-suspension design at most `MAX_CHECK_SPEEDS` check speeds and
`MAX_ACTIVE_STATES` states. Every count is refused by `require_at_most`.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator

from .errors import InputError, TooLargeError

__all__ = ["MAX_CARS", "MAX_GRID_POINTS", "MAX_PHASE", "MEMORY_ENV", "BUFFETING_GRID_POINTS", "BUFFETING_CHUNK_POINTS",
           "BUFFETING_RECORD_VALUES", "BUFFETING_PSD_VALUES", "CORCOS_MAX_CARS", "H2_MAX_CARS", "MAX_CHECK_SPEEDS",
           "MAX_ACTIVE_STATES", "memory_limit", "memory_limit_override", "parse_size", "format_size", "require_memory",
           "require_at_most", "require_points", "require_count", "require_cars", "require_h2_cars", "require_h2_states",
           "dense_state_bytes", "locus_bytes", "dense_dof_bytes", "banded_bytes", "design_bytes", "wave_point_bytes",
           "buffeting_bytes", "stability_map_bytes", "buffeting_result_bytes", "buffeting_report_bytes"]

MAX_CARS = 1_000_000
"""Largest train: a banded steady-state solve of a million cars takes about 2.5 GB and 10 s;
anything longer is no longer a train (25 000 km of 25 m cars)."""

MAX_GRID_POINTS = 10_000_000
"""Largest range parsed from ``START:STOP:STEP``: at a dense eigen-solve per speed (the
cheapest per-point work of the speed scans) ten million points already take days."""

MAX_PHASE = 1e14
"""Largest phase (rad) of a sinusoid the code evaluates (k* L along a train, omega t over a
window): beyond it double precision keeps less than 0.1 rad of the phase."""

H2_MAX_CARS = 8
"""Longest train of a damper design's H2 objective: its Kronecker-form Lyapunov solve has
(4N)^2 unknowns (1024 at 8 cars)."""

MEMORY_ENV = "TRAINSS_MAX_MEMORY"

BUFFETING_GRID_POINTS = 200_000
"""Largest frequency grid of a buffeting response at one speed (and of each part merged into it):
the modal and band grids of these trains take a few hundred to a few thousand points."""

BUFFETING_CHUNK_POINTS = 1024
"""Frequencies of one batched block-tridiagonal solve of a buffeting response (its memory below)."""

BUFFETING_RECORD_VALUES = 5e7
"""Largest buffeting realisation and simulation, times x generalized forces with the lead-in:
400 MB a record of float64, and the simulation keeps some five."""

BUFFETING_PSD_VALUES = 2e7
"""A buffeting response keeps its PSDs (unless told) while they hold at most this many values (160 MB)."""

CORCOS_MAX_CARS = 64
"""A partially coherent field couples every pair of cars: dense (2N)^3 work per frequency."""

MAX_CHECK_SPEEDS = 5000
"""Most speeds at which `trainss.design_active` checks its closed loop (an interconnection and
a dense eigen-solve of up to `MAX_ACTIVE_STATES` states each, some 0.1 s: 5000 take minutes)."""

MAX_ACTIVE_STATES = 400
"""Largest design model of `trainss.design_active` (train, disturbance filters and W_d states):
its Riccati and H-infinity solves are O(n^3) on a 2n-dimensional Hamiltonian at every grid speed."""

_DEFAULT_FRACTION = 0.5  # of the physical memory: the rest is the system's and other jobs'
_FALLBACK_BYTES = 4 * 2**30  # when the physical memory cannot be read
_SUFFIXES = {"": 1, "B": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
_override: list[float] = []

# Bytes per unit of work (peak resident memory measured with ru_maxrss on the operations
# named, then rounded up by about a factor of two):
# - a dense state-space job on n states (assembly, first_order, control.ss, eigenvalues and
#   eigenvectors, the energy groups of `onsets`): 10 copies of an n x n float64 matrix
#   (measured: 3.3-3.7 copies for `modes`, 6.1-6.8 for `plant`, 6.8-7.1 for `onsets`,
#   N = 200-400 cars), and for loci 80 bytes per entry and parameter value (eigenvectors and
#   shapes kept at every value: 24 copies measured at 2 values);
_DENSE_STATE_COPIES = 10
_LOCUS_BYTES_PER_ENTRY = 80
# - a banded solve (sparse assembly and one banded LU per frequency): 5 kB per car plus
#   64 B per car and frequency (measured: 2.3 kB per car for `steady_state`, 1e5-4e5 cars;
#   the output is 2N complex numbers, 32 B per car, per frequency);
_BANDED_BYTES_PER_CAR = 5_000
_BANDED_BYTES_PER_CAR_AND_FREQUENCY = 64
# - a CasADi damper design: 40 kB + 16 kB per car at every force speed of its band (measured
#   with ru_maxrss: 32, 42 and 63 kB per speed for 2, 4 and 8 cars, 400-800 speeds);
_DESIGN_BYTES_PER_SPEED = 40_000
_DESIGN_BYTES_PER_SPEED_AND_CAR = 16_000
# - a buffeting response (frozen field): the banded solves of a chunk of up to 1024
#   frequencies at 1 kB per car and frequency (measured: 720 B for 500-8000 cars at 314
#   frequencies, which fit one chunk), and each speed's spectra kept until its grid is done,
#   128 B per car and frequency (64 B: y, alpha, stroke, two ends, three floor points);
_BUFFETING_BYTES_PER_CAR_AND_SOLVED_FREQUENCY = 1_000
_BUFFETING_BYTES_PER_CAR_AND_KEPT_FREQUENCY = 128
# - a buffeting response's results, per speed: its RMS arrays (8 B a value) and each speed's
#   bookkeeping (1 kB), and each mode's share (2N modes at every car and floor point), kept per
#   speed and copied into one array at the end (two copies); all doubled (measured with
#   ru_maxrss between 200 and 800 speeds of 20 cars: 46 kB a speed with the mode shares);
# - the infinite train at one k: the roots, shapes and slopes kept (some 400 B) and the
#   branch following's sorting arrays.
_WAVE_BYTES_PER_POINT = 2_000


def parse_size(text: str) -> float:
    """Bytes of a size such as ``"500M"``, ``"64G"``, ``"1e9"``; ``"none"`` is no limit.

    Examples
    --------
    >>> from trainss._limits import parse_size
    >>> parse_size("64G") == 64 * 2**30, parse_size("1e9"), parse_size("none")
    (True, 1000000000.0, inf)
    """
    cleaned = str(text).strip().upper().removesuffix("IB").removesuffix("B")
    if cleaned in ("NONE", "INF", "UNLIMITED"):
        return math.inf
    unit = cleaned[-1:] if cleaned[-1:] in _SUFFIXES else ""
    try:
        value = float(cleaned[:len(cleaned) - len(unit)]) * _SUFFIXES[unit]
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"memory size {text!r} is not valid; give bytes or a size such as 500M, 64G "
                         "or 1.5T (or 'none' for no limit)")
    return value


def format_size(nbytes: float) -> str:
    """A byte count for people: ``"17.2 GB"``.

    Examples
    --------
    >>> from trainss._limits import format_size
    >>> format_size(1.5e3), format_size(17.2e9), format_size(3e21)
    ('1.5 kB', '17.2 GB', '3e+09 TB')
    """
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= size:
            value = nbytes / size
            return f"{value:.3g} {unit}" if value < 1e4 else f"{value:.2g} {unit}"
    return f"{nbytes:.0f} B"


def _physical_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):  # not a POSIX system
        return float(_FALLBACK_BYTES / _DEFAULT_FRACTION)


def _limit_and_source() -> tuple[float, str]:
    if _override:
        return _override[-1], "set by --max-memory"
    text = os.environ.get(MEMORY_ENV)
    if text:
        return parse_size(text), f"set by {MEMORY_ENV}"
    return _DEFAULT_FRACTION * _physical_memory(), "half of this machine's memory"


def memory_limit() -> float:
    """The memory a single job may take, bytes (``inf``: no limit).

    Examples
    --------
    >>> from trainss._limits import memory_limit, memory_limit_override
    >>> with memory_limit_override(2**30):
    ...     memory_limit() == 2**30
    True
    """
    return _limit_and_source()[0]


@contextlib.contextmanager
def memory_limit_override(nbytes: float) -> Iterator[None]:
    """Use ``nbytes`` as the limit inside the block (the command line's ``--max-memory``).

    Examples
    --------
    >>> import math
    >>> from trainss._limits import memory_limit, memory_limit_override
    >>> with memory_limit_override(math.inf):
    ...     memory_limit()
    inf
    """
    _override.append(float(nbytes))
    try:
        yield
    finally:
        _override.pop()


def require_memory(what: str, nbytes: float) -> None:
    """Refuse (`trainss.TooLargeError`) a job whose estimate exceeds the limit.

    Examples
    --------
    >>> from trainss._limits import memory_limit_override, require_memory
    >>> with memory_limit_override(1e9):
    ...     require_memory("a 2-car job", 1e6)
    ...     require_memory("modes of a 100000-car train", 2.5e13)
    Traceback (most recent call last):
    ...
    trainss.errors.TooLargeError: modes of a 100000-car train would need about 25 TB of memory; the limit is 1 GB (set by --max-memory); raise it with --max-memory SIZE or TRAINSS_MAX_MEMORY=SIZE (e.g. 64G) if this machine really has the memory
    """  # noqa: E501 - a doctest's output: the message is one line
    limit, source = _limit_and_source()
    if nbytes > limit:
        raise TooLargeError(f"{what} would need about {format_size(nbytes)} of memory; the limit is "
                            f"{format_size(limit)} ({source}); raise it with --max-memory SIZE or "
                            f"{MEMORY_ENV}=SIZE (e.g. 64G) if this machine really has the memory")


def require_at_most(count: float, limit: float, message: str) -> None:
    """Refuse (`trainss.TooLargeError`, with ``message``) a job of ``count`` units above ``limit``.

    The one refusal of a count (NaN is refused too); `require_points`, `require_count` and
    `require_cars` word their messages and call it, and a check whose message names its
    argument's allowed range itself (``n_cars``, ``check_step``) calls it directly.

    Examples
    --------
    >>> from trainss._limits import MAX_CARS, require_at_most
    >>> require_at_most(2e6, MAX_CARS, "n_cars = 2000000 is out of range; allowed range: integers 1..1000000")
    Traceback (most recent call last):
    ...
    trainss.errors.TooLargeError: n_cars = 2000000 is out of range; allowed range: integers 1..1000000
    """
    if not count <= limit:
        raise TooLargeError(message)


def require_points(name: str, count: float) -> None:
    """Refuse a grid of more than `MAX_GRID_POINTS` points before it is allocated.

    Examples
    --------
    >>> from trainss._limits import require_points
    >>> require_points("--speeds", 1e18)
    Traceback (most recent call last):
    ...
    trainss.errors.TooLargeError: --speeds has 1e+18 points; the limit is 10000000 points (a coarser STEP or a shorter range)
    """  # noqa: E501 - a doctest's output: the message is one line
    require_count(name, count, MAX_GRID_POINTS, "points", "a coarser STEP or a shorter range")


def require_count(what: str, count: float, limit: float, unit: str, remedy: str) -> None:
    """Refuse (`trainss.TooLargeError`) ``count`` units of work beyond ``limit``, before they are allocated.

    Parameters
    ----------
    what : str
        What is counted (the message's subject).
    count : float
        How many ``unit`` it has (NaN is refused).
    limit : float
        The most allowed.
    unit : str
        What is counted, plural (``"points"``).
    remedy : str
        How to stay within the limit.

    Examples
    --------
    >>> from trainss._limits import require_count
    >>> require_count("the frequency grid at U = 100 m/s", 3e5, 2e5, "points", "lower grid_density")
    Traceback (most recent call last):
    ...
    trainss.errors.TooLargeError: the frequency grid at U = 100 m/s has 3e+05 points; the limit is 200000 points (lower grid_density)
    """  # noqa: E501 - a doctest's output: the message is one line
    require_at_most(count, limit, f"{what} has {count:.3g} {unit}; the limit is {limit:.0f} {unit} ({remedy})")


def require_cars(n_cars: int, limit: int, what: str, why: str) -> None:
    """Refuse (`trainss.TooLargeError`) a method's work on a train of more than ``limit`` cars.

    Parameters
    ----------
    n_cars : int
        Cars of the train.
    limit : int
        The most the method takes (`H2_MAX_CARS`, `CORCOS_MAX_CARS`).
    what : str
        The method, as its argument reads (``"objective='h2'"``).
    why : str
        What grows with the train beyond reach.

    Examples
    --------
    >>> from trainss._limits import CORCOS_MAX_CARS, require_cars
    >>> require_cars(65, CORCOS_MAX_CARS, "coherence = 'corcos'", "every pair of cars coupled")
    Traceback (most recent call last):
    ...
    trainss.errors.TooLargeError: n_cars = 65 is out of range for coherence = 'corcos'; allowed range 1..64 (every pair of cars coupled)
    """  # noqa: E501 - a doctest's output: the message is one line
    require_at_most(n_cars, limit, f"n_cars = {n_cars} is out of range for {what}; allowed range 1..{limit} ({why})")


def require_h2_cars(n_cars: int, what: str) -> None:
    """Refuse an H2 norm by the Kronecker-form Lyapunov solve on more than `H2_MAX_CARS` cars.

    Examples
    --------
    >>> from trainss._limits import require_h2_cars
    >>> require_h2_cars(9, "objective='h2'")
    Traceback (most recent call last):
    ...
    trainss.errors.TooLargeError: n_cars = 9 is out of range for objective='h2'; allowed range 1..8 (the Lyapunov solve has (4N)^2 unknowns)
    """  # noqa: E501 - a doctest's output: the message is one line
    require_cars(n_cars, H2_MAX_CARS, what, "the Lyapunov solve has (4N)^2 unknowns")


def require_h2_states(n_states: int, what: str) -> None:
    """Refuse an H2 norm by the Kronecker-form Lyapunov solve of more than 4 `H2_MAX_CARS` states.

    The states of a bogie train's first-order model (14 a car with roll and
    free frames): the same n^2 unknowns as `require_h2_cars` allows the
    paper's car (4 states a car).

    Examples
    --------
    >>> from trainss._limits import require_h2_states
    >>> require_h2_states(42, "objective='h2'")
    Traceback (most recent call last):
    ...
    trainss.errors.TooLargeError: the train's first-order model has 42 states for objective='h2'; allowed range 1..32 (the Lyapunov solve has n^2 unknowns)
    """  # noqa: E501 - a doctest's output: the message is one line
    limit = 4 * H2_MAX_CARS
    require_at_most(n_states, limit, f"the train's first-order model has {n_states} states for {what}; allowed range "
                                     f"1..{limit} (the Lyapunov solve has n^2 unknowns)")


def dense_state_bytes(n_states: int) -> float:
    """Peak memory of a dense state-space job (matrices, eigenvalues, vectors) on n states.

    Examples
    --------
    >>> from trainss._limits import dense_state_bytes, format_size
    >>> format_size(dense_state_bytes(4 * 10_000_000))
    '1.3e+05 TB'
    """
    return _DENSE_STATE_COPIES * 8.0 * float(n_states) ** 2


def locus_bytes(n_states: int, n_values: int) -> float:
    """Peak memory of eigenvalues and eigenvectors followed over ``n_values`` parameter values.

    Examples
    --------
    >>> from trainss._limits import dense_state_bytes, locus_bytes
    >>> locus_bytes(100, 3) == dense_state_bytes(100) + 3 * 80 * 100**2
    True
    """
    return dense_state_bytes(n_states) + _LOCUS_BYTES_PER_ENTRY * float(n_values) * float(n_states) ** 2


def dense_dof_bytes(n_dof: int, copies: int = 4) -> float:
    """Memory of ``copies`` dense n_dof x n_dof float64 matrices (M, C, K and a work copy).

    Examples
    --------
    >>> from trainss._limits import dense_dof_bytes
    >>> dense_dof_bytes(10)
    3200.0
    """
    return copies * 8.0 * float(n_dof) ** 2


def banded_bytes(n_cars: int, n_frequencies: int = 1) -> float:
    """Peak memory of sparse assembly and banded solves at ``n_frequencies`` frequencies.

    Examples
    --------
    >>> from trainss._limits import banded_bytes, format_size
    >>> format_size(banded_bytes(10_000_000))
    '50.6 GB'
    """
    return float(n_cars) * (_BANDED_BYTES_PER_CAR + _BANDED_BYTES_PER_CAR_AND_FREQUENCY * float(n_frequencies))


def design_bytes(n_cars: int, n_speeds: int) -> float:
    """Peak memory of a CasADi damper design over ``n_speeds`` force speeds.

    Examples
    --------
    >>> from trainss._limits import design_bytes, format_size
    >>> format_size(design_bytes(2, 5_000_000))
    '360 GB'
    """
    return float(n_speeds) * (_DESIGN_BYTES_PER_SPEED + _DESIGN_BYTES_PER_SPEED_AND_CAR * float(n_cars))


def buffeting_bytes(n_cars: int, n_frequencies: int) -> float:
    """Peak memory of a buffeting response on grids of ``n_frequencies`` points at most.

    Examples
    --------
    >>> from trainss._limits import buffeting_bytes, format_size
    >>> format_size(buffeting_bytes(2000, 314))
    '719 MB'
    """
    n_f = float(n_frequencies)
    return banded_bytes(n_cars) + float(n_cars) * (
        _BUFFETING_BYTES_PER_CAR_AND_SOLVED_FREQUENCY * min(n_f, BUFFETING_CHUNK_POINTS)
        + _BUFFETING_BYTES_PER_CAR_AND_KEPT_FREQUENCY * n_f)


def buffeting_result_bytes(n_speeds: int, n_cars: int, n_positions: int, modes: bool) -> float:
    """Memory of a buffeting response's results at ``n_speeds`` speeds (what grows with the speeds).

    Examples
    --------
    >>> from trainss._limits import buffeting_result_bytes, format_size
    >>> format_size(buffeting_result_bytes(400_000, 5, 3, True))
    '3.58 GB'
    """
    n, p = float(n_cars), float(n_positions)
    per_speed = 1_000 + 8.0 * n * (4 + 5 * p)
    if modes:
        per_speed += 2 * 8.0 * 2 * n * (n * p + 2)
    return 2 * float(n_speeds) * per_speed


def buffeting_report_bytes(n_speeds: int, n_cars: int) -> float:
    """Memory of ``trainss buffeting --json``'s report: its dict of lists and its text.

    Measured with tracemalloc: 7.7, 12.2 and 26 kB a speed and car at 5, 20 and 64 cars
    (about 5 kB + 330 B a car, the modes' shares of each car), doubled.

    Examples
    --------
    >>> from trainss._limits import buffeting_report_bytes, format_size
    >>> format_size(buffeting_report_bytes(400_000, 5))
    '26.6 GB'
    """
    return 2.0 * float(n_speeds) * float(n_cars) * (5_000 + 330.0 * float(n_cars))


def stability_map_bytes(n_points: int, n_modes: int, processes: int) -> float:
    """Peak memory of a stability map: its eigenvalues and each process's dense problem.

    The map's ``n_points`` x ``n_modes`` complex eigenvalues are held about four times over
    (chunks, merged, reordered, netCDF); each of the ``processes`` local processes holds one
    dense state-space problem of ``n_modes`` states.

    Examples
    --------
    >>> from trainss._limits import dense_state_bytes, stability_map_bytes
    >>> stability_map_bytes(100, 20, 2) == 4 * 16 * 100 * 20 + 2 * dense_state_bytes(20)
    True
    """
    return 4 * 16.0 * float(n_points) * float(n_modes) + float(processes) * dense_state_bytes(n_modes)


def wave_point_bytes(n_points: int) -> float:
    """Memory of the infinite train's roots, shapes and branches at ``n_points`` wavenumbers.

    Examples
    --------
    >>> from trainss._limits import wave_point_bytes
    >>> wave_point_bytes(1000)
    2000000.0
    """
    return _WAVE_BYTES_PER_POINT * float(n_points)
