"""Part 2 Fig. 7: effect of the Coriolis pair and of all fluid damping on the dispersion in air."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np

from trainss import dispersion, preset
from trainss._branches import companion_roots
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main
from trainss.model import bloch_blocks

FIGURE = "fig07"
TITLE = "Effect of the Coriolis terms and of all fluid damping on wave propagation, beta = 0.72, u = 50"

K0 = 1.0e4
BASE = preset("sakuma2008-table1-air")
MOVING = BASE.replace(U=50 * BASE.dimensionless(K0).velocity_scale)
TEXT_READING = "the text's 'Coriolis terms' removed"
CORIOLIS_NOTE = "what-the-coriolis-terms-are"
SAME = 1e-6  # curves closer than this (relative) are drawn as one, with both labels
MUCH_SMALLER = 0.5  # "much smaller": at most half
SHORT = {"C_N = C_T/1.4 (Table 1), all terms": "C_N = C_T/1.4", "C_N = 1.4 C_T (the text), all terms": "C_N = 1.4 C_T"}


def _paper_coriolis_reading(params):
    """Blocks without the two terms Part 2's text calls "the Coriolis terms".

    Its sentence lists 2 chi mu u dalpha/dtau (Eq. 1) and (2 mu l^3 C_N u / 3 pi) dalpha/dtau (Eq. 2),
    which leaves the partner -2 chi mu l u dy/dtau of the gyroscopic pair in Eq. 2. The entries are taken
    from the model's own blocks, not re-typed.
    """
    full = bloch_blocks(params)
    no_friction = bloch_blocks(params, without="friction_damping")
    C = full.C.copy()
    C[0, 1] = 0.0
    C[1, 1] = no_friction.C[1, 1]
    return dataclasses.replace(full, C=C)


def _frequencies(blocks, k: np.ndarray) -> np.ndarray:
    """Re omega (rad/s) of the four waves at each k, ascending: (-Mode 2, -Mode 1, Mode 1, Mode 2).

    The quadratic eigenvalue problem (K(k) + s C(k) + s^2 M) Q = 0, s = i omega, through its companion
    matrix: a route independent of `trainss.dispersion`'s closed-form quartic.
    """
    return np.sort(companion_roots(blocks.M, blocks.damping(k), blocks.stiffness(k)).real, axis=1)


def _asymmetry(f: np.ndarray, k: np.ndarray) -> float:
    """max |f(k) - f(-k)| / mean f of one branch."""
    return float(np.max(np.abs(f - f[np.argsort(-k)])) / np.mean(f))


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    k = np.linspace(-math.pi, math.pi, 1601)
    to_omega = 2 * math.pi / MOVING.dimensionless(K0).time_scale
    full = dispersion(MOVING, k)
    cases = {  # Re f (Hz) of Mode 1 and Mode 2, the Re omega > 0 branches
        "all terms": full.f_hz[:, [0, 2]],
        "without Coriolis pair": dispersion(MOVING, k, without="coriolis").f_hz[:, [0, 2]],
        "without all fluid damping": dispersion(MOVING, k, without="fluid_damping").f_hz[:, [0, 2]],
        TEXT_READING: _frequencies(_paper_coriolis_reading(MOVING), k)[:, 2:] / (2 * math.pi),
        "C_N = C_T/1.4 (Table 1), all terms": dispersion(MOVING.replace(C_N=MOVING.C_T / 1.4), k).f_hz[:, [0, 2]],
        "C_N = 1.4 C_T (the text), all terms": dispersion(MOVING.replace(C_N=1.4 * MOVING.C_T), k).f_hz[:, [0, 2]],
    }
    drawn: list[tuple[list[str], np.ndarray]] = []  # curves that coincide share one line and one legend entry
    for name, f in cases.items():
        same = next((d for d in drawn if np.max(np.abs(d[1] - f)) <= SAME * np.max(np.abs(f))), None)
        if same:
            same[0].append(name)
        else:
            drawn.append(([name], f))
    fig, axes = new_figure(2, 1, sharex=True, figsize=(8, 8))
    styles = ["-", "--", "-.", ":", (0, (1, 3)), (0, (5, 2, 1, 2))]
    for (names, f), style in zip(drawn, styles):
        for ax, column in zip(axes, (0, 1)):
            label = names[0] + (f" (same curve: {'; '.join(SHORT.get(n, n) for n in names[1:])})" if names[1:] else "")
            ax.plot(k, f[:, column], ls=style, label=label)
    for ax, mode in zip(axes, (1, 2)):
        ax.set_ylabel(f"Mode {mode}: Re f [Hz]")
        ax.secondary_yaxis("right", functions=(lambda x: x * to_omega, lambda w: w / to_omega)) \
            .set_ylabel("Re omega [1] (k0 = 1e4)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", loc="best")
    axes[1].set_xlabel("k [rad per car]")
    axes[0].set_title(f"Fig. 7: beta = 0.72, u = 50 (U = {MOVING.U:.1f} m/s), C_N/C_T = 1, k_theta = 0")
    save(fig, out_dir / "fig07.png")

    asym = {name: [_asymmetry(f[:, i], k) for i in (0, 1)] for name, f in cases.items()}
    route = float(np.max(np.abs(_frequencies(bloch_blocks(MOVING), k)[:, 2:] / (2 * math.pi) - cases["all terms"]))
                  / np.mean(cases["all terms"]))
    checks = [Check.verification(FIGURE, "companion-matrix eigenvalues vs trainss.dispersion, all terms", route,
                                 0.0, "1", atol=1e-9,
                                 note="largest |Re f| difference over the mean: the quartic closed form of "
                                      "dispersion() against numpy's eigenvalues of the 4 x 4 companion matrix")]
    for mode, i in ((1, 0), (2, 1)):
        ratio = asym["without Coriolis pair"][i] / asym["all terms"][i]
        checks += [
            Check.context(FIGURE, f"Mode {mode} asymmetry, all terms", asym["all terms"][i], "1",
                          note="max |f(k) - f(-k)| over the mean f: the flow's forward/backward shift"),
            Check.qualitative(
                FIGURE, f"Mode {mode} asymmetry without the Coriolis pair, over all terms",
                "when only the Coriolis forces are deleted, the shifts are much smaller than for the case which "
                "includes the fluid damping terms", ratio, ratio <= MUCH_SMALLER, "1",
                criterion=f"ratio <= {MUCH_SMALLER:g}",
                note="the model's shift vanishes entirely: the friction damping left is symmetric (diagonal C), "
                     "so det D(omega, k) = det D(omega, -k); the paper implies some shift remains",
                see=CORIOLIS_NOTE),
            Check.context(FIGURE, f"Mode {mode} asymmetry, the text's 'Coriolis terms' removed, over all terms",
                          asym[TEXT_READING][i] / asym["all terms"][i], "1",
                          note="removing 2 chi mu l u alpha' (Eq. 1) and (2 mu l^3 C_N u/3 pi) alpha' (Eq. 2) as "
                               "Part 2's sentence lists them, keeping -2 chi mu l u y' in Eq. 2",
                          see=CORIOLIS_NOTE),
            Check.qualitative(
                FIGURE, f"Mode {mode} asymmetry without all fluid damping", "when the fluid damping terms "
                "including the Coriolis ones are deleted, the curves become symmetric with respect to k = 0",
                asym["without all fluid damping"][i], asym["without all fluid damping"][i] < 1e-9, "1",
                criterion="max |f(k) - f(-k)| / mean f < 1e-9 (round-off)"),
        ]
    for name in ("C_N = C_T/1.4 (Table 1), all terms", "C_N = 1.4 C_T (the text), all terms"):
        change = float(np.max(np.abs(cases[name] - cases["all terms"])) / np.mean(cases["all terms"]))
        checks.append(Check.qualitative(
            FIGURE, f"{name.split(' (')[0]} against C_N = C_T: largest change of Re f",
            "a calculation with C_N/C_T = 1.4 was conducted, but exactly the same results as for C_N/C_T = 1.0 "
            "were obtained", change, change < 1e-3, "1",
            criterion="largest change over the mean f < 1e-3 (invisible in a plot)",
            note="the ratio enters only the small static term -(2 mu l/pi)(C_T - C_N) u^2 alpha and the friction "
                 "damping", see="the-friction-ratio-of-table-1"))
    return checks


if __name__ == "__main__":
    script_main(run)
