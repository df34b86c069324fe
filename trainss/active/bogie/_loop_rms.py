"""RMS values of a bogie loop under the true sources (ride's machinery) and the sensor noise."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from ..._integrals import integrate
from ...comfort import wd_weighting, weighted_rms_from_psd
from ...errors import InputError
from ...parameters import BogieTrainParameters
from ...ride import system_psds

__all__ = ["LoopRMS", "loop_rms"]


# ---- statistics under the true sources --------------------------------------------------------
@dataclass(frozen=True)
class LoopRMS:
    """RMS values of a loop at one speed: per source, the noise's share, and all together (SI).

    Attributes
    ----------
    names : list of str
        The loop's outputs.
    by_source : dict
        RMS of every output per source (and ``"noise"``), keyed by the source's name.
    total : ndarray
        RMS of every output under all sources and the noise together.
    """

    names: list
    by_source: dict
    total: np.ndarray

    def value(self, name: str, source: str | None = None) -> float:
        """RMS of the output ``name`` (all sources, or one)."""
        i = self.names.index(name)
        return float(self.total[i] if source is None else self.by_source[source][i])


def loop_rms(loop: control.StateSpace, params: BogieTrainParameters, sources: dict, noise: np.ndarray,
             grid_density: float = 1.0) -> LoopRMS:
    """RMS of every output of a `bogie_loop` under the sources (ride's machinery) and the sensor noise.

    The accelerations' W_d-weighted RMS under the sources is taken from their
    unweighted PSD by `trainss.comfort.weighted_rms_from_psd` (as
    `trainss.ride_response` does), under the noise from the loop's W_d states
    (Lyapunov). ``noise`` holds the one-sided densities of the measurements.
    """
    names = list(loop.output_labels)
    f, knots, psds = system_psds(loop, params, sources, grid_density=grid_density)
    accel = [i for i, n in enumerate(names) if n.startswith("a_") and not n.startswith("a_wd_")]
    weighted = [names.index("a_wd_" + names[i][2:]) for i in accel]
    by_source = {}
    for name, psd in psds.items():
        variance = integrate(psd, f, knots)
        variance[weighted] = weighted_rms_from_psd(f, psd[accel], wd_weighting(), breaks_hz=knots) ** 2
        by_source[name] = variance
    # white measurement noise: two-sided intensity density^2 / 2 (a strictly proper path to every output)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (loop.A, loop.B, loop.C, loop.D))
    first = len(loop.input_labels) - noise.size
    B_n, D_n = B[:, first:], D[:, first:]
    if np.any(D_n):
        raise InputError("the controller passes the sensor noise straight to the commands (infinite RMS force); "
                         "give the skyhook a roll-off")
    W = np.diag(noise**2 / 2)
    X = scipy.linalg.solve_continuous_lyapunov(A, -B_n @ W @ B_n.T)
    noise_var = np.einsum("ij,jk,ik->i", C, X, C)
    by_source["noise"] = noise_var
    total = sum(by_source.values())
    return LoopRMS(names=names, by_source={k: np.sqrt(v) for k, v in by_source.items()}, total=np.sqrt(total))
