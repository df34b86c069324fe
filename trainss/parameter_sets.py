"""Built-in parameter sets: Sakuma, Paidoussis & Price (2008), Part 2, Tables 1-3, and a railway vehicle.

``hs-bogie`` is a high-speed passenger car on bogies (`BogieTrainParameters`;
every value and its source are in docs/vehicles.md) in the paper's tunnel at
300 km/h.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .errors import InputError
from .parameters import BogieTrainParameters, TrainParameters

__all__ = ["preset", "presets", "paper_k0"]


@dataclass(frozen=True)
class _Preset:
    description: str
    fields: dict[str, Any]
    k0: float | None  # the reference stiffness the paper uses with this table, N/m (None: not a table)
    kind: type = TrainParameters


_TABLE1 = dict(
    n_cars=5, car_length=25.0, radius=1.77, rho_car=151.6, beta=0.72,
    k_f=3.53e5, k_b=3.53e5, k_eta=9.8e3, k_theta=0.0,
    C_T=0.01288, C_N=0.01288, C_D=0.0, C_b=0.157, f_n=1.0, f_t=0.8,
)

_TABLE2 = dict(
    n_cars=5, car_length=25.0, radius=1.77, rho_car=151.6, beta=0.72,
    tunnel_radius_ratio=2.24, rho_f=1.23, U=102.3,
    C_N=0.00644, C_T=0.01288, C_D=0.0, C_b=0.157, f_n=1.0, f_t=0.8,
    k_f=3.53e5, k_b=3.53e5, k_theta=3.0e7, k_eta=9.8e3,
    c_f=7.66e4, c_b=7.66e4, c_theta=0.0, c_eta=0.0,
)

_PRESETS: dict[str, _Preset] = {
    "sakuma2008-table1-vacuum": _Preset(
        "Table 1 in vacuum: bogie cars (beta = 0.72), k_theta = 0, no damping, no fluid",
        dict(_TABLE1, rho_f=0.0), 1.0e4),
    "sakuma2008-table1-air": _Preset(
        "Table 1 in a tunnel (R*/a = 2.24, air), k_theta = 0, no mechanical damping, U = 0",
        dict(_TABLE1, rho_f=1.23, tunnel_radius_ratio=2.24, U=0.0), 1.0e4),
    "sakuma2008-table2": _Preset(
        "Table 2: five bogie cars in a tunnel at 102.3 m/s with support dampers",
        dict(_TABLE2), 3.53e5),
    "sakuma2008-table3": _Preset(
        "Table 3: Table 2 without mechanical damping (the c_ph,min resonance study)",
        dict(_TABLE2, c_f=0.0, c_b=0.0), 1.0e4),
    "hs-bogie": _Preset(
        "a high-speed passenger car on bogies, with roll (docs/vehicles.md): 8 cars in the Table 2 tunnel "
        "(R*/a = 2.24, its fluid coefficients) at 300 km/h",
        # the vehicle is BogieTrainParameters' defaults; the tunnel and flow are Table 2's
        dict(n_cars=8, tunnel_radius_ratio=2.24, rho_f=1.23, U=300 / 3.6,
             C_N=0.00644, C_T=0.01288, C_D=0.0, C_b=0.157, f_n=1.0, f_t=0.8),
        None, BogieTrainParameters),
}


def presets() -> dict[str, str]:
    """Names of the built-in presets with one-line descriptions.

    Examples
    --------
    >>> from trainss import presets
    >>> sorted(presets())[:3]
    ['hs-bogie', 'sakuma2008-table1-air', 'sakuma2008-table1-vacuum']
    """
    return {name: p.description for name, p in _PRESETS.items()}


def _lookup(name: str) -> _Preset:
    try:
        return _PRESETS[name]
    except KeyError:
        raise InputError(f"unknown preset {name!r}; valid presets: {', '.join(_PRESETS)}") from None


def preset(name: str, **overrides: Any) -> TrainParameters:
    """A built-in parameter set, with optional field overrides.

    Parameters
    ----------
    name : str
        A preset name (see `presets`).
    **overrides
        Fields to change, by field name (SI); an unknown name raises
        `trainss.parameters.UnknownParameterError`.

    Returns
    -------
    TrainParameters or BogieTrainParameters
        ``hs-bogie`` is a `BogieTrainParameters` (the paper's tables are
        `TrainParameters`).

    Examples
    --------
    >>> from trainss import preset
    >>> p = preset("sakuma2008-table2", n_cars=10)
    >>> p.n_cars, p.U
    (10, 102.3)
    >>> train = preset("hs-bogie", n_cars=16)
    >>> type(train).__name__, train.n_cars, round(train.U * 3.6, 6)
    ('BogieTrainParameters', 16, 300.0)
    """
    entry = _lookup(name)
    return entry.kind().replace(**entry.fields).replace(**overrides)


def paper_k0(name: str) -> float:
    """The reference stiffness k0 (N/m) Part 2 uses with a table.

    Table 2 states k0 = k_b = 3.53e5 N/m; Tables 1 and 3 list k0 = 1.0e4 N/m.

    Parameters
    ----------
    name : str
        A preset name (see `presets`).

    Examples
    --------
    >>> from trainss import paper_k0
    >>> paper_k0("sakuma2008-table1-air")
    10000.0
    """
    k0 = _lookup(name).k0
    if k0 is None:
        raise InputError(f"preset {name!r} is not one of the paper's tables; it has no reference stiffness k0")
    return k0
