"""The whole bogie train with a controller on its actuated cars (`bogie_loop`)."""

from __future__ import annotations

from collections.abc import Iterable

import control
import numpy as np

from ..._checks import car_list, real_scalar
from ...errors import InputError
from ...model import coordinate_layout, speed_model
from ...parameters import BogieTrainParameters
from ...statespace import FLOOR_POINTS, plant
from ._signals import (
    ENDS,
    bogie_train,
    measurement_names,
)

__all__ = ["bogie_loop"]


# ---- the loop on the whole train --------------------------------------------------------------
def bogie_loop(params: BogieTrainParameters, controller: tuple, cars: Iterable[int], *, U: float | None = None,
               comfort_cars: Iterable[int] | None = None, feedback: str = "measurements",
               family=None) -> control.StateSpace:
    """The whole train with a controller on cars' actuators, SI.

    The controller acts on the secondary actuators of ``cars``.

    Parameters
    ----------
    params : BogieTrainParameters
        The train (at its speed, or ``U``).
    controller : tuple of ndarray
        (A_k, B_k, C_k, D_k), SI: inputs `measurement_names` of ``cars``
        (or, with ``feedback="secondary_rates"``, the secondary elongation
        rates ``vs_front[j]``, ``vs_rear[j]`` in place of the strokes), outputs
        the commands ``u_front[j]``, ``u_rear[j]`` (N).
    cars : iterable of int
        The actuated cars.
    U : float, optional
        Speed, m/s (default ``params.U``).
    comfort_cars : iterable of int, optional
        Cars whose floor accelerations are outputs (default ``cars``).
    feedback : {"measurements", "secondary_rates"}
        What the controller's stroke inputs read (the identity test's damper).
    family : SpeedModel, optional
        The train's speed polynomial (built when not given).

    Returns
    -------
    control.StateSpace
        Inputs: the track (``y_t[w]``, ``psi_t[w]``; not on fixed frames), the forces (``Fy[j]``,
        ``Mz[j]``) and one noise per measurement (``n:<name>``, in its unit);
        outputs: ``a_<point>[j]`` and ``a_wd_<point>[j]`` of the comfort cars,
        ``ds_<end>[j]`` and the commands ``u_<end>[j]`` of the actuated cars.

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.active.bogie import bogie_loop, skyhook_controller
    >>> train = preset("hs-bogie", n_cars=2)
    >>> loop = bogie_loop(train, skyhook_controller(3e4, (2,)), [2])
    >>> loop.output_labels[-2:]
    ['u_front[2]', 'u_rear[2]']
    """
    bogie_train(params)
    cars = tuple(car_list("cars", list(cars), params.n_cars))
    shown = cars if comfort_cars is None else tuple(car_list("comfort_cars", list(comfort_cars), params.n_cars))
    U = float(params.U if U is None else real_scalar("U", U, low=0.0, unit="m/s"))
    family = speed_model(params) if family is None else family
    stroke_group = "secondary" if feedback == "measurements" else "secondary_rates"
    if feedback not in ("measurements", "secondary_rates"):
        raise InputError(f"feedback = {feedback!r}; allowed: 'measurements', 'secondary_rates'")
    groups = ("floor", "comfort", "secondary", "secondary_rates", "supports")
    # frames held still (bogies="fixed") have no wheelsets and so no track input
    driven = ("actuators", "track", "forces") if coordinate_layout(params).n_wheelsets else ("actuators", "forces")
    train = plant(family, groups, U=U, inputs=driven, actuators=cars,
                  output_cars={"floor": sorted(set(shown) | set(cars)), "comfort": list(shown),
                               "secondary": list(cars), "secondary_rates": list(cars), "supports": list(cars)})
    A, B, C, D = (np.asarray(m, dtype=float) for m in (train.A, train.B, train.C, train.D))
    outputs, inputs = list(train.output_labels), list(train.input_labels)
    n_u = 2 * len(cars)
    B_u, B_w = B[:, :n_u], B[:, n_u:]
    names = measurement_names(cars)
    if stroke_group == "secondary_rates":
        names = [name.replace("ds_", "vs_", 1) if name.startswith("ds_") else name for name in names]
    rows_y = [outputs.index(name) for name in names]
    z_names = ([f"a_{p}[{j}]" for j in shown for p in FLOOR_POINTS] + [f"a_wd_{p}[{j}]" for j in shown
                                                                         for p in FLOOR_POINTS]
               + [f"ds_{e}[{j}]" for j in cars for e in ENDS])
    rows_z = [outputs.index(name) for name in z_names]
    A_k, B_k, C_k, D_k = (np.asarray(m, dtype=float) for m in controller)
    C_y, D_yu, D_yw = C[rows_y], D[rows_y, :n_u], D[rows_y, n_u:]
    n_y = len(rows_y)
    # u = C_k x_k + D_k (y + v), y = C_y x + D_yu u + D_yw w: solve the algebraic loop once
    M = np.linalg.inv(np.eye(n_u) - D_k @ D_yu)
    u_x, u_k = M @ D_k @ C_y, M @ C_k
    u_w, u_v = M @ D_k @ D_yw, M @ D_k
    y_x, y_k = C_y + D_yu @ u_x, D_yu @ u_k
    y_w, y_v = D_yw + D_yu @ u_w, np.eye(n_y) + D_yu @ u_v
    A_cl = np.block([[A + B_u @ u_x, B_u @ u_k], [B_k @ y_x, A_k + B_k @ y_k]])
    B_cl = np.block([[B_w + B_u @ u_w, B_u @ u_v], [B_k @ y_w, B_k @ y_v]])
    C_z, D_zu, D_zw = C[rows_z], D[rows_z, :n_u], D[rows_z, n_u:]
    C_cl = np.vstack([np.hstack([C_z + D_zu @ u_x, D_zu @ u_k]), np.hstack([u_x, u_k])])
    D_cl = np.vstack([np.hstack([D_zw + D_zu @ u_w, D_zu @ u_v]), np.hstack([u_w, u_v])])
    u_names = [f"u_{e}[{j}]" for j in cars for e in ENDS]
    return control.ss(A_cl, B_cl, C_cl, D_cl, inputs=inputs[n_u:] + [f"n:{name}" for name in names],
                      outputs=z_names + u_names, name="bogie loop", params={"U": U})
