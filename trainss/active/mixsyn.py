"""Mixed-sensitivity (S/KS/T) weights and the augmented generalized plant of that H-infinity problem.

The plant G is the design plant from the commands to the measurements (the
train with its hardware, the design's units: mm, mm/s, mm/s^2 out, kN in).
As python-control's ``augw`` builds it, w is a signal at the measurements,
e = w - G u the error the controller sees, and

    z = [W1 e; W2 u; W3 G u],  v = e,

so that with u = K v the closed loop from w to z is [W1 S; W2 K S; W3 T],
S = (I + G K)^-1, T = G K S. Each weight is SISO and acts on every channel
alone (a diagonal weight). D21 = I, so the measurement side needs no added
noise channel; ``hinf_synthesis`` needs D11 = 0 (W1 strictly proper) and D12
of full column rank (W2 with a nonzero feedthrough gives it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg

from .._critical import eigensystem
from ..errors import InputError, InputTypeError
from .hinf import GeneralizedPlant

__all__ = ["MixsynWeights"]

_NAMES = ("W1", "W2", "W3")
_RANK_RTOL = 1e-10


def _matrices(name: str, weight: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(a, b, c, d) of a SISO continuous-time weight, or None when omitted."""
    if weight is None:
        return None
    if not isinstance(weight, (control.TransferFunction, control.StateSpace)):
        raise InputTypeError(f"MixsynWeights.{name} = {weight!r} is not a control.TransferFunction or "
                             "control.StateSpace; allowed: a SISO continuous-time weight or None")
    if weight.ninputs != 1 or weight.noutputs != 1:
        raise InputError(f"MixsynWeights.{name} has {weight.noutputs} outputs and {weight.ninputs} inputs; "
                         "allowed: SISO (it is applied to every channel alone)")
    if weight.dt not in (0, None):
        raise InputError(f"MixsynWeights.{name} has dt = {weight.dt!r}; allowed: continuous time (dt = 0)")
    system = control.ss(weight)
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (system.A, system.B, system.C, system.D))
    return a, b, c, d


@dataclass(frozen=True)
class MixsynWeights:
    """Mixed-sensitivity (S/KS/T) weights of an H-infinity design.

    Parameters
    ----------
    W1 : control.TransferFunction or control.StateSpace, optional
        Weight on the sensitivity S at the measurements; strictly proper
        (the problem's D11 is W1's feedthrough and must be zero).
    W2 : control.TransferFunction or control.StateSpace, optional
        Weight on K S, the commands; its feedthrough (nonzero) makes the
        problem regular.
    W3 : control.TransferFunction or control.StateSpace, optional
        Weight on the complementary sensitivity T at the measurements.

    Notes
    -----
    Each weight is SISO, continuous time (s in rad/s), applied to every
    channel alone, and acts in the design's units (measurements in mm,
    mm/s, mm/s^2; commands in kN). At least one must be given; each must be
    stable with its poles left of -``sigma`` (the design shifts them with
    the plant).

    Examples
    --------
    >>> import control
    >>> from trainss.active import MixsynWeights
    >>> w = MixsynWeights(W1=control.tf([1.0], [1.0, 6.0]), W2=control.tf([0.1], [1.0]))
    >>> w.to_dict()["W1"]
    {'num': [1.0], 'den': [1.0, 6.0]}
    """

    W1: control.TransferFunction | control.StateSpace | None = None
    W2: control.TransferFunction | control.StateSpace | None = None
    W3: control.TransferFunction | control.StateSpace | None = None

    def __post_init__(self) -> None:
        found = [_matrices(name, getattr(self, name)) for name in _NAMES]
        if all(m is None for m in found):
            raise InputError("MixsynWeights: W1, W2 and W3 are all None; allowed: at least one weight")
        w1 = found[0]
        if w1 is not None and np.any(w1[3] != 0):
            raise InputError(f"MixsynWeights.W1 has feedthrough {float(w1[3][0, 0])!r}; allowed: 0 (W1 strictly "
                             "proper: the H-infinity synthesis needs D11 = 0)")

    def matrices(self) -> dict:
        """The weights' state-space matrices.

        Returns
        -------
        dict
            ``{"W1": (a, b, c, d), "W2": ..., "W3": ...}``, None where omitted.

        Examples
        --------
        >>> import control
        >>> from trainss.active import MixsynWeights
        >>> w = MixsynWeights(W1=control.tf([1.0], [1.0, 6.0]), W2=control.tf([0.1], [1.0]))
        >>> w.matrices()["W1"][0], w.matrices()["W3"]
        (array([[-6.]]), None)
        """
        return {name: _matrices(name, getattr(self, name)) for name in _NAMES}

    def states(self, n_y: int, n_u: int) -> int:
        """The number of weight states in the augmented plant.

        Parameters
        ----------
        n_y : int
            Measurements (W1 and W3 are applied to each).
        n_u : int
            Commands (W2 is applied to each).

        Returns
        -------
        int

        Examples
        --------
        >>> import control
        >>> from trainss.active import MixsynWeights
        >>> MixsynWeights(W1=control.tf([1.0], [1.0, 6.0]), W2=control.tf([0.1], [1.0])).states(6, 2)
        6
        """
        counts = {name: 0 if m is None else m[0].shape[0] for name, m in self.matrices().items()}
        return (counts["W1"] + counts["W3"]) * n_y + counts["W2"] * n_u

    def to_dict(self) -> dict:
        """Each weight's numerator and denominator.

        Returns
        -------
        dict
            ``{"W1": {"num": [...], "den": [...]}, ...}``, None where omitted.

        Examples
        --------
        >>> import control
        >>> from trainss.active import MixsynWeights
        >>> MixsynWeights(W2=control.tf([0.1], [1.0])).to_dict()
        {'W1': None, 'W2': {'num': [0.1], 'den': [1.0]}, 'W3': None}
        """
        out: dict = {}
        for name in _NAMES:
            weight = getattr(self, name)
            if weight is None:
                out[name] = None
                continue
            tf = control.tf(weight)
            out[name] = {"num": np.atleast_1d(np.squeeze(tf.num[0][0])).astype(float).tolist(),
                         "den": np.atleast_1d(np.squeeze(tf.den[0][0])).astype(float).tolist()}
        return out


def check_poles(weights: MixsynWeights, sigma: float) -> None:
    """Refuse a weight with a pole at Re(s) >= -sigma: shifted with the plant, it could not be stabilised."""
    for name, m in weights.matrices().items():
        if m is None or m[0].size == 0:
            continue
        worst = float(np.max(eigensystem(m[0]).real))
        if worst >= -sigma:
            raise InputError(f"hinf_weights.{name} has a pole at Re(s) = {worst:.4g} 1/s; allowed: every pole at "
                             f"Re(s) < -sigma = {-sigma:g} 1/s (the weights are shifted by sigma with the plant)")


def _diagonal(m: tuple, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    a, b, c, d = m
    eye = np.eye(n)
    return np.kron(eye, a), np.kron(eye, b), np.kron(eye, c), float(d[0, 0]) * eye


def augmented_plant(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, weights: MixsynWeights,
                    sigma: float = 0.0) -> GeneralizedPlant:
    """The mixed-sensitivity generalized plant of G = (A, B, C, D), sigma-shifted.

    Inputs (w, u), outputs (z, v) as `control.augw` orders them: the states
    are G's, then W1's, W2's and W3's, one copy per channel.
    """
    n_y, n_u = C.shape[0], B.shape[1]
    m = weights.matrices()
    blocks_A, rows_Bw, rows_Bu = [A], [np.zeros((A.shape[0], n_y))], [B]
    pieces = []
    for name, n in (("W1", n_y), ("W2", n_u), ("W3", n_y)):
        if m[name] is None:
            continue
        a, b, c, d = _diagonal(m[name], n)
        pieces.append((name, a, b, c, d))
    n_states = A.shape[0] + sum(p[1].shape[0] for p in pieces)
    couple = np.zeros((n_states, n_states))
    offset = A.shape[0]
    C_z: list[np.ndarray] = []
    D_12: list[np.ndarray] = []
    for name, a, b, c, d in pieces:
        k = a.shape[0]
        here = slice(offset, offset + k)
        blocks_A.append(a)
        C_row = np.zeros((c.shape[0], n_states))
        C_row[:, here] = c
        if name == "W1":  # driven by e = w - C x - D u
            couple[here, :A.shape[0]] = -b @ C
            rows_Bw.append(b)
            rows_Bu.append(-b @ D)
            C_row[:, :A.shape[0]] = -d @ C
            D_12.append(-d @ D)
        elif name == "W2":  # driven by u
            rows_Bw.append(np.zeros((k, n_y)))
            rows_Bu.append(b)
            D_12.append(d)
        else:  # W3, driven by G u = C x + D u
            couple[here, :A.shape[0]] = b @ C
            rows_Bw.append(np.zeros((k, n_y)))
            rows_Bu.append(b @ D)
            C_row[:, :A.shape[0]] = d @ C
            D_12.append(d @ D)
        C_z.append(C_row)
        offset += k
    A_aug = scipy.linalg.block_diag(*blocks_A) + couple + sigma * np.eye(n_states)
    C_v = np.hstack([-C, np.zeros((n_y, n_states - A.shape[0]))])
    return GeneralizedPlant(A=A_aug, B1=np.vstack(rows_Bw), B2=np.vstack(rows_Bu), C1=np.vstack(C_z), C2=C_v,
                            D12=np.vstack(D_12), D21=np.eye(n_y), D22=-D)


def check_regular(plant: GeneralizedPlant, where: str) -> None:
    """Refuse weights that leave D12 without full column rank (D21 = I always has full row rank)."""
    D12 = plant.D12
    values = np.linalg.svd(D12, compute_uv=False)
    rank = int(np.sum(values > _RANK_RTOL * max(1.0, float(values.max(initial=0.0)))))
    if rank < D12.shape[1]:
        raise InputError(f"hinf_weights: D12 = [-W1(inf) D; W2(inf) I; W3(inf) D] {where} has rank {rank}, below "
                         f"the {D12.shape[1]} commands (the synthesis needs full column rank); give W2 a nonzero "
                         "feedthrough")
