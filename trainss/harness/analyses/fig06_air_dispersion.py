"""Part 2 Fig. 6: dispersion in a tunnel at u = 0 and u = 50, beta = 0.72 and 1.0 (k0 = 1.0e4 N/m)."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from trainss import dispersion, preset
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "fig06"
TITLE = "Dispersion relations in air at u = 0 and 50 (k0 = 1.0e4 N/m), bogie and articulated cars"

BASE = preset("sakuma2008-table1-air")  # C_N = C_T, k_theta = 0, no mechanical damping
K0 = 1.0e4
U_50 = 50 * BASE.dimensionless(K0).velocity_scale  # 172.2 m/s; the paper's footnote says 166 m/s
SPEED_NOTE = (f"u = 50 is U = {U_50:.1f} m/s with k0 = 1e4 (the paper's footnote: 166 m/s, a 3.6 % different "
              "velocity scale); results here are at u = 50")
K0_NOTE = "two-reference-stiffnesses-k0"
MUCH_SMALLER = 0.5  # "much smaller": at most half


def _shift(k, f0, f50, mode):
    """Mean frequency shift (relative) and the move in k of Mode 1's minimum / Mode 2's maximum."""
    pick = np.argmin if mode == 1 else np.argmax
    return float(f50.mean() / f0.mean() - 1), float(k[pick(f50)] - k[pick(f0)])


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    k = np.linspace(-math.pi, math.pi, 2001)
    to_omega = 2 * math.pi / BASE.dimensionless(K0).time_scale
    fig, axes = new_figure(2, 2, sharex=True, figsize=(10, 7))
    shifts, asymmetry = {}, 0.0
    for col, beta in enumerate((0.72, 1.0)):
        curves = {u: dispersion(BASE.replace(beta=beta, U=U_50 * u / 50), k).f_hz for u in (0.0, 50.0)}
        asymmetry = max(asymmetry, float(np.max(np.abs(curves[0.0] - curves[0.0][::-1]))))
        for row, (branch, mode) in enumerate(((0, 1), (2, 2))):
            shifts[beta, mode] = _shift(k, curves[0.0][:, branch], curves[50.0][:, branch], mode)
            ax = axes[row, col]
            for u, style in ((0.0, ":"), (50.0, "-")):
                ax.plot(k, curves[u][:, branch], style, color=f"C{col}",
                        label=f"u = {u:g} (U = {U_50 * u / 50:.0f} m/s)")
            ax.set_title(f"Mode {mode}, beta = {beta}", fontsize="medium")
            ax.secondary_yaxis("right", functions=(lambda f: f * to_omega, lambda w: w / to_omega)) \
                .set_ylabel("Re omega [1] (k0 = 1e4)")
            ax.set_ylabel("Re f [Hz]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
    for ax in axes[1]:
        ax.set_xlabel("k [rad per car]")
    fig.suptitle("Fig. 6: C_N/C_T = 1, k_theta = 0, no mechanical damping (dotted u = 0, solid u = 50)")
    save(fig, out_dir / "fig06.png")

    checks = [Check.qualitative(FIGURE, "u = 0: symmetric in k", "when the train is stationary (u = 0), the "
                                "dispersion relations of Modes 1 and 2 are symmetric with respect to k = 0",
                                asymmetry, asymmetry < 1e-9, "Hz",
                                criterion="largest |f(k) - f(-k)| < 1e-9 Hz (round-off)")]
    claims = {0.72: "for beta = 0.72 both curves for Modes 1 and 2 shift to lower dimensionless frequencies "
                    "(downwards) and also to lower dimensionless wavenumber (to the left)",
              1.0: "for beta = 1.0 with u = 50, the results are similar, but the shifts are much smaller than "
                   "for beta = 0.72"}
    for beta in (0.72, 1.0):
        for mode in (1, 2):
            down, left = shifts[beta, mode]
            if beta == 1.0 and mode == 2:
                checks.append(Check.qualitative(
                    FIGURE, "beta = 1.0, Mode 2: frequency shift u = 0 -> 50", "for beta = 1.0 ... the curve of "
                    "Mode 2 shifts to a higher frequency", down, down > 0, "1",
                    criterion="mean Re f over k higher at u = 50",
                    note=f"the model's Mode 2 moves down by {100 * abs(down):.1f} % (its lowest and highest points "
                         "too), half as much as for beta = 0.72; " + SPEED_NOTE, see=K0_NOTE))
            else:
                checks.append(Check.qualitative(
                    FIGURE, f"beta = {beta}, Mode {mode}: frequency shift u = 0 -> 50", claims[beta], down,
                    down < 0, "1", criterion="mean Re f over k lower at u = 50",
                    note=f"{100 * down:+.2f} %; " + SPEED_NOTE, see=K0_NOTE))
            extreme = "minimum" if mode == 1 else "maximum"
            checks.append(Check.qualitative(
                FIGURE, f"beta = {beta}, Mode {mode}: move in k of the band's {extreme}", claims[beta], left,
                left < 0, "rad", criterion=f"the {extreme} of Re f moves to negative k",
                note=f"from k = 0 at u = 0 to k = {left:.3f} rad at u = 50"))
    checks.append(Check.qualitative(
        FIGURE, "beta = 0.72: move in k, Mode 1 over Mode 2", "the shift to lower dimensionless wavenumber is "
        "considerably larger for Mode 1 than for Mode 2", shifts[0.72, 1][1] / shifts[0.72, 2][1],
        shifts[0.72, 1][1] / shifts[0.72, 2][1] >= 2, "1", criterion="ratio >= 2"))
    for mode, index, what in ((1, 0, "frequency"), (1, 1, "k"), (2, 1, "k")):
        ratio = shifts[1.0, mode][index] / shifts[0.72, mode][index]
        checks.append(Check.qualitative(
            FIGURE, f"Mode {mode}: {what} shift, beta = 1.0 over beta = 0.72",
            "for beta = 1.0 ... the shifts are much smaller than for beta = 0.72", ratio,
            0 <= ratio <= MUCH_SMALLER, "1", criterion=f"same direction, at most {MUCH_SMALLER:g} times as large",
            note="the paper's conclusion (b): the flow affects bogie cars more than articulated ones"))
    return checks


if __name__ == "__main__":
    script_main(run)
