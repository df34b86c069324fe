"""Part 2 Fig. 8: Re omega versus u at k = pi and k = 0.1 pi, and the divergence onsets."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from trainss import preset, wave_loci
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "fig08"
TITLE = "Frequency loci versus speed at k = pi and 0.1 pi; divergence of the infinite train"

PARAMS = preset("sakuma2008-table1-air")  # beta = 0.72, C_N = C_T, k_theta = 0, no mechanical damping
K0 = 1.0e4  # N/m: Fig. 8's dimensionless speeds use Table 1's k0
K0_NOTE = "two-reference-stiffnesses-k0"
READING_NOTE = ("the paper reads its plot to about 1 (u ~ 104, 109); with k0 = 1e4 the model's onset is "
                "{:.2f}; with the footnote's velocity scale (u = 50 <-> 166 m/s) it would be {:.1f}")
ALMOST = 0.05  # "almost symmetric": |Re omega+ + Re omega-| within 5 % of |Re omega|


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    g = PARAMS.dimensionless(K0)
    V0 = g.velocity_scale
    speeds = np.linspace(0.0, 120.0, 481) * V0
    to_omega = 2 * math.pi / g.time_scale
    fig, axes = new_figure(1, 2, sharey=True, figsize=(11, 5))
    checks = []
    l, mu, chi, kb = float(g.l[0]), g.mu, g.chi, float(g.k_b[0])
    exact_pi = PARAMS.beta * math.sqrt(l * kb / (chi * mu))
    for ax, k, paper in zip(axes, (math.pi, 0.1 * math.pi), ("104", "109")):
        loci = wave_loci(PARAMS, k, speeds, k0=K0)
        name = f"k = {k / math.pi:g} pi"
        f_hz = loci.omega.real / (2 * math.pi)
        for branch in range(4):
            ax.plot(loci.speeds, f_hz[:, branch], color=f"C{branch // 2}", ls="-" if branch % 2 == 0 else "--",
                    label=f"Mode {loci.mode[branch]} (shape at u = 0)" if branch % 2 == 0 else None)
        for onset in loci.onsets:
            ax.axvline(onset.U_mps, color="k", lw=0.8, ls=":")
            ax.annotate(f"{onset.type} u = {onset.u:.2f}", (onset.U_mps, 0.05), rotation=90, fontsize="small",
                        xytext=(-12, 0), textcoords="offset points")
        ax.axvspan(90 * V0, speeds[-1], color="0.92", zorder=0, lw=0)
        ax.axhline(0, color="0.5", lw=0.6)
        ax.set_xlabel("U [m/s]")
        ax.secondary_xaxis("top", functions=(lambda U: U / V0, lambda u: u * V0)).set_xlabel("u [1] (k0 = 1e4)")
        ax.set_title(f"{name} (shaded: u > 90, 'for reference' in the paper)", fontsize="medium")
        ax.grid(True, alpha=0.3)
        first = loci.onsets[0]
        footnote_u = first.U_mps / (166.0 / 50.0)
        checks += [
            Check.quantitative(FIGURE, f"first onset u, {name}", paper, first.u, "1", approximate=True,
                               note=READING_NOTE.format(first.u, footnote_u), see=K0_NOTE),
            Check.qualitative(FIGURE, f"onset type, {name}", "the loci coalesce practically on the u-axis ... "
                              "there is no longer a backward travelling wave, which physically corresponds to a "
                              "divergence", first.type, first.type == "divergence",
                              criterion="the first onset is a divergence (the critical root has Re omega = 0)",
                              note=f"critical root at f = {first.f_hz:.2e} Hz"),
            Check.context(FIGURE, f"onset speed U, {name}", first.U_mps, "m/s",
                          note="dimensional speed of the onset (k0 = 1e4)", see=K0_NOTE),
        ]
        stable = [o.u for o in loci.onsets if o.u <= 90]
        checks.append(Check.qualitative(
            FIGURE, f"no divergence or flutter for u <= 90, {name}", "in the range of the flow velocities we "
            "analyze (u <= 90), neither divergence nor flutter can be observed for the infinite-length train",
            min(o.u for o in loci.onsets), not stable, "1", criterion="the first onset is above u = 90"))
        below = loci.u <= 90
        w = loci.omega_dimensionless.real[below]
        mismatch = float(max(np.max(np.abs(w[:, a] + w[:, b]) / np.abs(w[:, a])) for a, b in ((0, 1), (2, 3))))
        checks += [
            Check.qualitative(FIGURE, f"loci almost symmetric about Re omega = 0, {name}", "both loci are almost "
                              "symmetric with respect to the Re(omega) = 0 axis", mismatch, mismatch < ALMOST, "1",
                              criterion=f"largest |Re omega+ + Re omega-| / |Re omega+| for u <= 90 < {ALMOST:g}"),
            Check.qualitative(FIGURE, f"upper and lower branches not exactly equal in size, {name}",
                              "the two absolute values of omega for the upper and lower branches are not exactly "
                              "equal at the same flow velocity", mismatch, mismatch > 1e-9, "1",
                              criterion="largest |Re omega+ + Re omega-| / |Re omega+| for u <= 90 > 1e-9",
                              note="at k = pi (and k = 0) C(k) and K(k) are real, so the roots come in pairs "
                                   "omega, -conj(omega) and the branches are exactly equal in size: Part 2's "
                                   "Eq. (7) says so too (its odd powers are imaginary when sin k = 0)"
                              if k == math.pi else "C(k), K(k) are complex at k = 0.1 pi: no pairing of roots"),
        ]
        if k == math.pi:
            checks.append(Check.verification(
                FIGURE, "k = pi onset against the det K = 0 closed form", first.u, exact_pi, "1", rtol=1e-6,
                note="u^2 = beta^2 k_b l/(chi mu) (k_theta = 0): exact even with the fluid damping, because the "
                     "root passes through omega = 0"))
    # Table 1 also lists C_N = C_T/1.4: the static friction term becomes circulatory (B_sigma != 0)
    alternative = wave_loci(PARAMS.replace(C_N=PARAMS.C_T / 1.4), math.pi, speeds, k0=K0).onsets
    checks.append(Check.context(
        FIGURE, "C_N = C_T/1.4, k = pi: first onset u", alternative[0].u, "1",
        note=f"{alternative[0].type} at f = {alternative[0].f_hz:.3f} Hz, where Modes 1 and 2 veer; the paper's "
             "'none for u <= 90' is stated for Fig. 8's C_N = C_T, where the model agrees",
        see="the-friction-ratio-of-table-1"))
    axes[0].set_ylabel("Re f [Hz]")
    axes[1].secondary_yaxis("right", functions=(lambda f: f * to_omega, lambda w: w / to_omega)) \
        .set_ylabel("Re omega [1] (k0 = 1e4)")
    axes[0].legend(fontsize="small", loc="center left")
    fig.suptitle("Fig. 8: beta = 0.72, C_N/C_T = 1, k_theta = 0, no mechanical damping")
    save(fig, out_dir / "fig08.png")
    return checks


if __name__ == "__main__":
    script_main(run)
