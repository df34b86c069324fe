"""The controller and the plant of a design, per schedule speed: a `.mat` file and python-control objects.

The `.mat` file (scipy.io, MATLAB 5 format) holds, for the n schedule speeds:
``speeds_mps`` (n), ``controller_A``, ``controller_B``, ``controller_C``,
``controller_D`` (n x ...; SI: measurements in m, m/s, m/s^2, commands in N),
``plant_A``, ``plant_B``, ``plant_C``, ``plant_D`` (the train with its
hardware, continuous time, the delay as its Pade approximant), the signal
names (``measurements``, ``commands``, ``plant_inputs``, ``plant_outputs``),
``method``, ``rule`` (the interpolation rule in words), ``dt_s`` (0 for a
continuous controller), ``delay_s``, and for LQG the gains ``K`` and ``L``
(`Schedule.gains`).
"""

from __future__ import annotations

import pathlib

import numpy as np
import scipy.io

from .._arguments import check_instance
from ..errors import InputError

__all__ = ["save_controller", "controllers", "plants"]

RULE_TEXT = {
    "linear": "between schedule speeds: LQG gains K, L linear in U with the observer's model exact at U "
              "(continuous), or the controller matrices linear in U (sampled); held below the lowest positive "
              "design speed; an error outside the designed range",
    "nearest": "the controller of the nearest schedule speed; an error outside the designed range",
    "constant": "one controller for the whole designed range",
}


def _strings(names) -> np.ndarray:
    out = np.empty(len(names), dtype=object)
    out[:] = list(names)
    return out


def save_controller(design, path) -> pathlib.Path:
    """Write the controllers and plants per speed to a `.mat` file.

    Parameters
    ----------
    design : ActiveDesign
        The design.
    path : str or pathlib.Path
        The file to write (``.mat`` is appended when missing).

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import tempfile, pathlib, scipy.io
    >>> from trainss import design_active, preset
    >>> from trainss.active.export import save_controller
    >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
    ...                   robustness=False)
    >>> out = save_controller(d, pathlib.Path(tempfile.mkdtemp()) / "k.mat")
    >>> scipy.io.loadmat(out)["controller_A"].shape[0]
    3
    """
    check_instance("path", path, (str, pathlib.Path))
    target = pathlib.Path(path)
    if target.suffix != ".mat":
        target = target.with_suffix(target.suffix + ".mat")
    if not target.parent.is_dir():
        raise InputError(f"path = {str(path)!r}: its directory {str(target.parent)!r} does not exist")
    schedule = design.schedule
    speeds = schedule.speeds_mps
    found = [schedule.controller_matrices(float(U)) for U in speeds]
    systems = plants(design)
    data = {"speeds_mps": speeds, "method": design.method, "rule": RULE_TEXT[schedule.rule],
            "dt_s": schedule.dt or 0.0, "delay_s": design.hardware.delay_s,
            "measurements": _strings(schedule.measurements), "commands": _strings(schedule.commands),
            "plant_inputs": _strings(systems[0].input_labels), "plant_outputs": _strings(systems[0].output_labels)}
    for i, letter in enumerate("ABCD"):
        data[f"controller_{letter}"] = np.stack([f[i] for f in found])
        data[f"plant_{letter}"] = np.stack([np.asarray(getattr(sys, letter)) for sys in systems])
    data.update({key: value for key, value in schedule.gains().items() if key in ("K", "L")})
    scipy.io.savemat(target, data, do_compression=True)
    return target


def controllers(design) -> list:
    """The controller at every schedule speed (python-control).

    `Schedule.controllers`.

    Parameters
    ----------
    design : ActiveDesign
        The design.

    Returns
    -------
    list of control.StateSpace

    Examples
    --------
    >>> from trainss import design_active, preset
    >>> from trainss.active.export import controllers
    >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
    ...                   robustness=False)
    >>> [k.params["U"] for k in controllers(d)]
    [50.0, 100.0, 102.3]
    """
    return design.schedule.controllers()


def plants(design) -> list:
    """The train with its hardware at every schedule speed.

    `Schedule.plant`, as python-control objects.

    Parameters
    ----------
    design : ActiveDesign
        The design.

    Returns
    -------
    list of control.StateSpace

    Examples
    --------
    >>> from trainss import design_active, preset
    >>> from trainss.active.export import plants
    >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
    ...                   robustness=False)
    >>> plants(d)[0].ninputs
    4
    """
    return [design.schedule.plant(float(U)) for U in design.schedule.speeds_mps]
