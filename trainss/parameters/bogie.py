"""The railway vehicle: car bodies that yaw and roll on bogie frames (`BogieTrainParameters`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from .train import PER_CAR_FIELDS, PER_JOINT_FIELDS, TrainParameters

__all__ = ["BogieTrainParameters", "BOGIE_MODES"]


BOGIE_MODES = ("free", "fixed")
"""Values of `BogieTrainParameters.bogies`: bogie frames with their own coordinates, or none (held)."""


_BOGIE_PER_CAR = PER_CAR_FIELDS + ("body_mass", "body_yaw_inertia", "body_roll_inertia", "cg_height",
                                   "k_yaw_sec", "c_yaw_sec", "k_roll_sec", "c_roll_sec")
_BOGIE_PER_JOINT = PER_JOINT_FIELDS + ("k_roll_joint", "c_roll_joint")


@dataclass(frozen=True)
class BogieTrainParameters(TrainParameters):
    """A train of car bodies on bogies, with roll (SI units).

    Each car body has a lateral displacement y, a yaw alpha and a roll phi;
    it rests on two bogie frames (lateral y_b and yaw psi_b each; with
    ``jacobs``, N + 1 frames shared by neighbouring bodies) through the
    secondary suspension, and each frame on two kinematic wheelsets (they
    follow the track) through the primary suspension. docs/model.md gives
    every term and docs/vehicles.md the vehicle data; the defaults are the
    ``hs-bogie`` vehicle in still air (`trainss.preset` ``"hs-bogie"`` puts it
    in a tunnel at 300 km/h).

    The paper's fields keep their meaning where they still apply, and these
    change: ``rho_car`` and ``radius`` define the aerodynamic cylinder (the
    fluid terms, the dimensionless groups), while the body's mass and
    inertias are the explicit fields below; ``beta`` places the bogie pivots
    at zeta = -/+ beta l*; ``k_f``, ``k_b`` (N/m) and ``c_f``, ``c_b``
    (N s/m) are the **secondary lateral** spring and damper of the front and
    rear bogie of each car (both sides of a bogie together), the springs at
    ``secondary_height`` and the dampers at ``secondary_damper_height``. A
    Jacobs bogie carries two body ends: each end attaches with half of its
    value of every secondary element (k_f/k_b, c_f/c_b and the secondary
    yaw and roll elements).

    Heights are measured above the rail top; roll phi is positive when the
    roof moves toward +y (see docs/model.md, Coordinates and signs).

    Parameters
    ----------
    body_mass : float or tuple of float
        Car body mass m_c, kg (per car).
    body_yaw_inertia : float or tuple of float
        Body yaw inertia J_cz about its centre of gravity, kg m^2 (per car).
    body_roll_inertia : float or tuple of float
        Body roll inertia J_cx about its centre of gravity, kg m^2 (per car).
    cg_height : float or tuple of float
        Height h_cg of the body's centre of gravity, m (per car, > 0).
    floor_height : float
        Height h_f of the floor accelerometers (the ``floor`` and ``comfort``
        plant outputs), m.
    aero_height : float
        Height h_a of the aerodynamic cylinder's axis, m: every fluid force
        and the ``forces`` input Fy act there (so Fy also rolls the body by
        (h_a - h_cg) Fy).
    secondary_height : float
        Height h_s of the secondary lateral springs (air springs), m.
    secondary_damper_height : float
        Height h_d of the secondary lateral dampers, m.
    air_spring_height : float
        Height h_sz of the body's vertical supports (air-spring tops), m: the
        gravity term -m_c g (h_cg - h_sz) of the roll stiffness.
    k_yaw_sec, c_yaw_sec : float or tuple of float
        Secondary yaw stiffness (N m/rad; air-spring shear) and yaw-damper
        damping (N m s/rad) between body and each bogie frame, per bogie of
        each car. The yaw dampers are pure dampers (no series stiffness).
    k_roll_sec, c_roll_sec : float or tuple of float
        Secondary roll stiffness (N m/rad; air springs and anti-roll bar) and
        roll damping (N m s/rad), per bogie of each car.
    bogie_mass : float
        Mass m_b of a bogie frame, kg.
    bogie_yaw_inertia : float
        Yaw inertia J_bz of a bogie frame, kg m^2.
    k_prim_lat, c_prim_lat : float
        Primary lateral stiffness (N/m) and damping (N s/m) per wheelset
        (both axle boxes).
    k_prim_yaw, c_prim_yaw : float
        Primary yaw stiffness (N m/rad) and damping (N m s/rad) per wheelset.
    semi_wheelbase : float
        Half the distance a between a bogie's two wheelsets, m.
    coupler_height : float
        Height h_c of the lateral couplers k_eta, c_eta, m.
    k_roll_joint, c_roll_joint : float or tuple of float
        Inter-car roll stiffness (N m/rad) and damping (N m s/rad) on the
        roll difference of neighbouring bodies, per joint.
    actuator_height : float
        Height of the secondary lateral actuators (plant ``actuators``), m.
    bump_stop_clearance : float
        Free lateral play of the secondary suspension before the bump stops,
        m (the limit of the ``secondary`` stroke outputs).
    gravity : float
        Gravitational acceleration g, m/s^2 (0 removes the gravity roll term
        and the g phi of the floor accelerometers).
    jacobs : bool
        Articulated train: N bodies on N + 1 bogies, one shared at each joint
        (at the body ends zeta = -/+ l*); the end bogies stay at -/+ beta l*.
    bogies : {"free", "fixed"}
        ``"fixed"`` deletes the bogie coordinates: the secondary suspension
        then acts against frames held still (the paper's supports), an exact
        reduction, not stiff springs.
    roll : bool
        False deletes the roll coordinates (phi = 0 exactly).

    Other Parameters
    ----------------
    n_cars, car_length, radius, rho_car, beta : int or float
        As in `TrainParameters` (with the meanings above for ``rho_car``,
        ``radius`` and ``beta``); the default train has 8 cars.
    k_f, k_b, c_f, c_b : float or tuple of float
        The secondary lateral springs (N/m) and dampers (N s/m) of each
        car's front and rear bogie.
    k_eta, c_eta, k_theta, c_theta : float or tuple of float
        The couplers, per joint, as in `TrainParameters` (k_eta and c_eta at
        ``coupler_height``).
    rho_f, tunnel_radius_ratio, C_N, C_T, C_D, C_b, f_n, f_t, gamma, c_visc, U : float
        The flow and the speed, as in `TrainParameters`.

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> car = BogieTrainParameters(n_cars=1)
    >>> car.body_mass, car.cg_height, car.bogies
    (28000.0, 1.592, 'free')
    >>> BogieTrainParameters(n_cars=3, roll=False, bogies="fixed").replace(k_f=2.0e5).k_f
    200000.0
    """

    PER_CAR_FIELDS: ClassVar[tuple[str, ...]] = _BOGIE_PER_CAR
    PER_JOINT_FIELDS: ClassVar[tuple[str, ...]] = _BOGIE_PER_JOINT
    OPTION_FIELDS: ClassVar[dict[str, tuple[Any, ...]]] = {
        "jacobs": (False, True), "bogies": BOGIE_MODES, "roll": (True, False)}

    # the paper's fields with this vehicle's values (docs/vehicles.md)
    n_cars: int = 8
    radius: float = 1.888
    rho_car: float = 100.0
    beta: float = 0.7
    k_f: float | tuple[float, ...] = 4.0e5
    k_b: float | tuple[float, ...] = 4.0e5
    c_f: float | tuple[float, ...] = 6.0e4
    c_b: float | tuple[float, ...] = 6.0e4
    k_eta: float | tuple[float, ...] = 1.0e5
    c_theta: float | tuple[float, ...] = 1.44e5
    # the car body
    body_mass: float | tuple[float, ...] = 28000.0
    body_yaw_inertia: float | tuple[float, ...] = 1102730.0
    body_roll_inertia: float | tuple[float, ...] = 84560.0
    cg_height: float | tuple[float, ...] = 1.592
    floor_height: float = 1.30
    aero_height: float = 2.0
    # the secondary suspension
    secondary_height: float = 0.74
    secondary_damper_height: float = 0.622
    air_spring_height: float = 0.74
    k_yaw_sec: float | tuple[float, ...] = 605160.0
    c_yaw_sec: float | tuple[float, ...] = 1093500.0
    k_roll_sec: float | tuple[float, ...] = 1605160.0
    c_roll_sec: float | tuple[float, ...] = 35006.58
    # bogie frames and the primary suspension
    bogie_mass: float = 3000.0
    bogie_yaw_inertia: float = 2600.0
    k_prim_lat: float = 3.0e7
    c_prim_lat: float = 2.0e4
    k_prim_yaw: float = 1.7e8
    c_prim_yaw: float = 0.0
    semi_wheelbase: float = 1.25
    # couplers, actuators, limits
    coupler_height: float = 1.0
    k_roll_joint: float | tuple[float, ...] = 0.0
    c_roll_joint: float | tuple[float, ...] = 0.0
    actuator_height: float = 0.622
    bump_stop_clearance: float = 0.04
    gravity: float = 9.81
    # the exact reductions
    jacobs: bool = False
    bogies: str = "free"
    roll: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("jacobs", "roll"):
            object.__setattr__(self, name, bool(getattr(self, name)))

    @property
    def car_mass(self) -> float:
        """Body mass of the first car, kg (the explicit ``body_mass``, not the cylinder's)."""
        return float(self.per_car("body_mass")[0])

    @property
    def n_bogies(self) -> int:
        """Number of bogie frames: 2 N, or N + 1 with Jacobs bogies (0 when ``bogies="fixed"``).

        Examples
        --------
        >>> from trainss import BogieTrainParameters
        >>> BogieTrainParameters(n_cars=4).n_bogies, BogieTrainParameters(n_cars=4, jacobs=True).n_bogies
        (8, 5)
        """
        if self.bogies == "fixed":
            return 0
        return self.n_cars + 1 if self.jacobs else 2 * self.n_cars
