"""Where a response leaves the model's range: tunnel clearance, small yaw, the flow's Mach number.

The model is linear in small lateral motions of rigid cars inside a tube. A car
whose body line moves farther than the clearance between car and tunnel wall,
R* - a, would hit the wall; a yaw angle beyond `SMALL_ANGLE_RAD` breaks the
small-angle forms (sin alpha = alpha, the slender-body flow). Results that
report amplitudes (steady state, resonance sweeps, buffeting's 3 sigma) call
`tunnel_clearance` and `validity_warning` and carry its text; the CLI prints
it on stderr.

The fluid forces are those of an incompressible potential flow; the paper treats
its results above u = 90 (about 300 m/s) as indicative only. `speed_warning`
flags a train speed whose Mach number U / `SPEED_OF_SOUND_MPS` exceeds
`MACH_LIMIT`. The thresholds and the wording live here only.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SMALL_ANGLE_RAD", "SPEED_OF_SOUND_MPS", "MACH_LIMIT", "OUTSIDE", "CLEARANCE", "SMALL_ANGLE",
           "tunnel_clearance", "end_excursion", "validity_warning", "speed_warning", "speed_footnote"]

SMALL_ANGLE_RAD = 0.1
"""Largest yaw amplitude (rad) the linear model is trusted with: sin(0.1) = 0.1 (1 - 0.0017)."""

OUTSIDE = "outside the linear model"
"""What a response beyond either limit is (the wording of every warning, legend and note)."""
CLEARANCE = "the tunnel clearance R* - a"
"""The lateral limit, by name."""
SMALL_ANGLE = "the small-angle limit"
"""The yaw limit, by name."""

SPEED_OF_SOUND_MPS = 340.3
"""Speed of sound in air at 15 degC (ISO 2533 standard atmosphere, sea level), m/s; it depends on
temperature, not on pressure, so it holds in a partly evacuated tube too."""

MACH_LIMIT = 0.9
"""Largest Mach number U / c the model is trusted with: 306 m/s in air at 15 degC, where the paper
calls its incompressible-flow results indicative only (u > 90: 300 m/s by its footnote, 310 m/s on
k0 = 1e4 N/m; docs/paper-notes.md)."""


def tunnel_clearance(params) -> float:
    """Clearance between car and tunnel wall, R* - a, in m (inf in open air).

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss._validity import tunnel_clearance
    >>> round(tunnel_clearance(preset("sakuma2008-table2")), 3)
    2.195
    """
    ratio = float(params.tunnel_radius_ratio)
    return math.inf if math.isinf(ratio) else (ratio - 1.0) * float(params.radius)


def end_excursion(y_hat, alpha_hat, half_length) -> np.ndarray:
    """Largest lateral amplitude of each car's body line, m.

    The body line w = y + zeta alpha is largest in amplitude at an end,
    zeta = +-l*: max(|y_hat - l* alpha_hat|, |y_hat + l* alpha_hat|).

    Examples
    --------
    >>> from trainss._validity import end_excursion
    >>> end_excursion([1e-3], [1e-4], [12.5]).round(6).tolist()
    [0.00225]
    """
    y_hat = np.asarray(y_hat)
    arm = np.asarray(half_length, dtype=float) * np.asarray(alpha_hat)
    return np.maximum(np.abs(y_hat - arm), np.abs(y_hat + arm))


def validity_warning(lateral_m: float, clearance_m: float, yaw_rad: float | None = None,
                     what: str = "amplitude", *, yaw_what: str = "yaw") -> str:
    """One line saying how a response leaves the linear model, or "".

    Parameters
    ----------
    lateral_m : float
        The largest lateral displacement (m) of the response.
    clearance_m : float
        The tunnel clearance R* - a (m), `tunnel_clearance`.
    yaw_rad : float, optional
        The largest yaw amplitude (rad), compared with `SMALL_ANGLE_RAD`.
    what : str
        What the lateral number is (e.g. ``"steady-state amplitude"``).
    yaw_what : str
        What the yaw number is (e.g. ``"3 sigma of car 2's yaw"``).

    Examples
    --------
    >>> from trainss._validity import validity_warning
    >>> validity_warning(0.01, 2.195)
    ''
    >>> validity_warning(5.9, 2.195, 0.02, "resonance amplitude")
    'outside the linear model: resonance amplitude 5.9 m exceeds the tunnel clearance R* - a = 2.195 m'
    >>> validity_warning(0.1, 2.195, 0.24, yaw_what="3 sigma of car 2's yaw")
    "outside the linear model: 3 sigma of car 2's yaw 0.24 rad exceeds the small-angle limit 0.1 rad"
    """
    problems = []
    if math.isfinite(lateral_m) and lateral_m > clearance_m:
        problems.append(f"{what} {lateral_m:.3g} m exceeds {CLEARANCE} = {clearance_m:.4g} m")
    if yaw_rad is not None and math.isfinite(yaw_rad) and yaw_rad > SMALL_ANGLE_RAD:
        problems.append(f"{yaw_what} {yaw_rad:.3g} rad exceeds {SMALL_ANGLE} {SMALL_ANGLE_RAD:g} rad")
    return f"{OUTSIDE}: " + "; ".join(problems) if problems else ""


def speed_warning(speed_mps: float) -> str:
    """One line saying that a train speed is beyond the flow model's Mach range, or "".

    Parameters
    ----------
    speed_mps : float
        Train speed U, m/s.

    Returns
    -------
    str

    Examples
    --------
    >>> from trainss._validity import speed_warning
    >>> speed_warning(250.0)
    ''
    >>> print(speed_warning(340.0))
    U = 340 m/s is Mach 1.00 (c = 340.3 m/s), above the model's range Mach 0.9 (306.3 m/s): its incompressible flow is indicative only there
    """  # noqa: E501 - a doctest's output: the message is one line
    mach = float(speed_mps) / SPEED_OF_SOUND_MPS
    if not math.isfinite(mach) or mach <= MACH_LIMIT:
        return ""
    return (f"U = {float(speed_mps):g} m/s is Mach {mach:.2f} (c = {SPEED_OF_SOUND_MPS:g} m/s), above the model's "
            f"range {_RANGE.format(limit=MACH_LIMIT, speed=MACH_LIMIT * SPEED_OF_SOUND_MPS, unit='m/s')}")


_RANGE = "Mach {limit:g} ({speed:.4g} {unit}): its incompressible flow is indicative only there"


def speed_footnote(scale: float = 1.0, unit: str = "m/s") -> str:
    """The footnote of a table whose rows above the Mach range are starred.

    Parameters
    ----------
    scale : float
        Factor from m/s to the table's speed unit (3.6 for km/h).
    unit : str
        The table's speed unit.

    Returns
    -------
    str

    Examples
    --------
    >>> from trainss._validity import speed_footnote
    >>> print(speed_footnote(3.6, "km/h"))
    * above the model's range Mach 0.9 (1103 km/h): its incompressible flow is indicative only there
    """
    limit = _RANGE.format(limit=MACH_LIMIT, speed=MACH_LIMIT * SPEED_OF_SOUND_MPS * scale, unit=unit)
    return f"* above the model's range {limit}"
