"""Part 2 Fig. 10: amplitudes of the lateral force and yaw moment on a car versus wavelength."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import scipy.optimize

from trainss import force_amplitudes, force_zero_wavelengths, preset
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "fig10"
TITLE = "Generalized force amplitudes versus wavelength (Eqs. 17, 19)"


def _lateral_peak_near(params, guess: float) -> float:
    """Wavelength of the local maximum of |Q_y| nearest ``guess``, m."""
    best = scipy.optimize.minimize_scalar(lambda lam: -abs(force_amplitudes(params, [lam]).lateral[0]),
                                          bounds=(0.8 * guess, 1.2 * guess), method="bounded",
                                          options={"xatol": 1e-9})
    return float(best.x)


def _eqs_17_19(params, wavelength: float) -> tuple[float, float]:
    """Part 2 Eqs. (17) and (19) typed from the paper, dimensionless on k0 a and k0 a^2 (k0 = k_b)."""
    g = params.dimensionless()
    lam, l = wavelength / g.a, float(g.l[0])
    front = g.mu * lam * 0.06 * g.u**2 / (2 * math.pi**2)  # C_E = 0.06
    x = 2 * math.pi * l / lam
    return front * math.sin(x), front * (l * math.cos(x) - lam / (2 * math.pi) * math.sin(x))


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    params = preset("sakuma2008-table2")
    car_length = 25.0
    wavelengths = np.linspace(2.0, 60.0, 2000)
    fig, ax = new_figure(figsize=(6.4, 3.8))
    force_amplitudes(params, wavelengths).plot(ax=ax)
    lateral_zeros = force_zero_wavelengths(car_length, "lateral", 3)
    yaw_zeros = force_zero_wavelengths(car_length, "yaw", 2)
    for lam in lateral_zeros:
        ax.axvline(lam, color="C0", ls=":", lw=0.8)
    for lam in yaw_zeros:
        ax.axvline(lam, color="C3", ls=":", lw=0.8)
    ax.set_title("Fig. 10: l_car = 25 m; dotted: zeros found by root finding", fontsize=9)
    save(fig, out_dir / "fig10.png")

    g = params.dimensionless()
    at30 = force_amplitudes(params, [30.0])
    typed = _eqs_17_19(params, 30.0)
    checks = [Check.quantitative(FIGURE, f"lateral force zero n = {n}", text, float(lam), "m",
                                 note="sin(2 pi l*/lambda_E) = 0: lambda_E = l_car / n")
              for n, (lam, text) in enumerate(zip(lateral_zeros, ("25.0", "12.5", "8.33")), start=1)]
    checks += [
        Check.quantitative(FIGURE, "yaw moment zero (first root of tan x = x)", "17.5", float(yaw_zeros[0]), "m",
                           note="x = 2 pi l*/lambda_E = 4.4934"),
        Check.context(FIGURE, "yaw moment zero, second root", float(yaw_zeros[1]), "m",
                      note="x = 7.7253; below the paper's wavelength range of interest"),
        Check.quantitative(FIGURE, "local maximum of |Q_y| near 17.5 m", "17.5", _lateral_peak_near(params, 17.5),
                           "m", note="paper: at 17.5 m 'the lateral force has a peak value'; "
                                     "d/dlambda [lambda sin(x)] = sin x - x cos x = 0 is tan x = x, so the lateral "
                                     "extremum is exactly the yaw zero (Mz_hat = i dFy_hat/dk)"),
        Check.verification(FIGURE, "Q_y at 30 m, dimensionless on k0 a (Table 2, u = 5), against Eq. (17)",
                           float(at30.lateral[0] / (g.k0 * g.a)), typed[0], "1", rtol=1e-12,
                           note="force_amplitudes (SI, integrated over the car) against Eq. (17) typed from the "
                                "paper"),
        Check.verification(FIGURE, "Q_alpha at 30 m, dimensionless on k0 a^2, against Eq. (19)",
                           float(at30.yaw[0] / (g.k0 * g.a**2)), typed[1], "1", rtol=1e-12,
                           note="force_amplitudes against Eq. (19) typed from the paper"),
    ]
    return checks


if __name__ == "__main__":
    script_main(run)
