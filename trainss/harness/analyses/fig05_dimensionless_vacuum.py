"""Part 2 Fig. 5: dimensionless dispersion omega(k), c_ph and c_gp of the train in vacuum (beta = 1)."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from trainss import bands, dispersion, preset
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, printed_tolerance, script_main

FIGURE = "fig05"
TITLE = "Dimensionless dispersion relation in vacuum, beta = 1 (k0 = 1.0e4 N/m)"

PARAMS = preset("sakuma2008-table1-vacuum", beta=1.0, k_theta=3.0e7)
K0 = 1.0e4  # N/m, Table 1
SCALE_NOTE = ("Fig. 5's omega fits neither k0 = 1e4 (this row) nor k0 = k_b; its band ratio matches Table 1 "
              "with k_b/k0 ~ 40 (k0 ~ 8.8e3 N/m): only the scale differs")
PAPER_EDGES = {"Mode 1 lower": "2.38", "Mode 1 upper": "2.44", "Mode 2 lower": "4.2", "Mode 2 upper": "5.8"}


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    groups = PARAMS.dimensionless(K0)
    k = np.linspace(-math.pi, math.pi, 1201)
    disp = dispersion(PARAMS, k)
    to_omega = 2 * math.pi / groups.time_scale  # Hz -> Part 2's omega on k0 = 1e4
    to_velocity = groups.a * groups.time_scale  # Part 2's dimensionless velocity -> m/s
    omega = disp.omega.real / groups.time_scale

    fig, (ax_w, ax_v) = new_figure(2, 1, sharex=True, figsize=(7, 7))
    for branch in range(4):
        style = dict(color=f"C{branch // 2}", ls="-" if branch % 2 == 0 else ":")
        ax_w.plot(k, disp.f_hz[:, branch], **style, label=f"Mode {disp.mode[branch]}" if branch % 2 == 0 else None)
        if branch % 2 == 0:
            ax_v.plot(k, disp.phase_velocity[:, branch], color=f"C{branch // 2}",
                      label=f"Mode {disp.mode[branch]} c_ph")
            ax_v.plot(k, disp.group_velocity[:, branch], "--", color=f"C{branch // 2}",
                      label=f"Mode {disp.mode[branch]} c_gp")
    ax_w.set_ylabel("Re f [Hz]")
    ax_w.secondary_yaxis("right", functions=(lambda f: f * to_omega, lambda w: w / to_omega)) \
        .set_ylabel("omega [1] (k0 = 1e4 N/m)")
    ax_v.set_ylabel(f"c_ph, c_gp [m/s]\n(dimensionless: / {to_velocity:.3g} m/s)")
    ax_v.set_yscale("symlog", linthresh=1.0)
    ax_v.set_ylim(-1e4, 1e4)
    ax_v.set_xlabel("k [rad per car]")
    for ax in (ax_w, ax_v):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", ncol=2, loc="center right" if ax is ax_w else "upper left")
    ax_w.set_title("Fig. 5: vacuum, beta = 1 (Re f > 0 solid, < 0 dotted)")
    save(fig, out_dir / "fig05.png")

    b = bands(PARAMS).bands
    w = {f"Mode {m} {edge}": getattr(x, f"f_{'min' if edge == 'lower' else 'max'}_hz") * to_omega
         for m, x in ((1, b[0]), (2, b[1])) for edge in ("lower", "upper")}
    paper = {name: printed_tolerance(text, approximate=True) for name, text in PAPER_EDGES.items()}
    upper_ratio = paper["Mode 2 upper"][0] / paper["Mode 1 upper"][0]
    upper_rtol = (paper["Mode 2 upper"][1] / paper["Mode 2 upper"][0]
                  + paper["Mode 1 upper"][1] / paper["Mode 1 upper"][0])
    widths = [paper[f"Mode {m} upper"][0] - paper[f"Mode {m} lower"][0] for m in (1, 2)]
    width_errors = [paper[f"Mode {m} upper"][1] + paper[f"Mode {m} lower"][1] for m in (1, 2)]
    asymmetry = float(np.max(np.abs(omega - omega[::-1])))
    checks = [Check.quantitative(FIGURE, f"{name} edge omega (k = {'0' if 'lower' in name else 'pi'})", text,
                                 w[name], "1", approximate=True, note=SCALE_NOTE,
                                 see="two-reference-stiffnesses-k0")
              for name, text in PAPER_EDGES.items()]
    checks += [
        Check.quantitative(FIGURE, "Mode 2 / Mode 1 upper-edge ratio (scale-free)", upper_ratio,
                           w["Mode 2 upper"] / w["Mode 1 upper"], "1", rtol=upper_rtol,
                           note="independent of the reference scale; tolerance: the relative precisions of the "
                                "paper's '~ 5.8' and '~ 2.44' added"),
        Check.quantitative(FIGURE, "band width ratio Mode 2 / Mode 1 (scale-free)", widths[1] / widths[0],
                           (w["Mode 2 upper"] - w["Mode 2 lower"]) / (w["Mode 1 upper"] - w["Mode 1 lower"]), "1",
                           rtol=width_errors[1] / widths[1] + width_errors[0] / widths[0],
                           note="the paper's Mode 1 edges (2.38-2.44, each +-0.01) leave its width uncertain by a "
                                "third: a weak test"),
        Check.qualitative(FIGURE, "max |omega(k) - omega(-k)|: symmetric in k",
                          "the dispersion relations are symmetric with respect to k = 0", asymmetry,
                          asymmetry < 1e-9, "1", criterion="largest |omega(k) - omega(-k)| < 1e-9 (round-off)",
                          note="in vacuum forward and backward waves travel at the same speed: standing waves exist"),
    ]
    return checks


if __name__ == "__main__":
    script_main(run)
