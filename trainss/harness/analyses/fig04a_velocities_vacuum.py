"""Part 2 Fig. 4(a): c_ph, c_gp and the amplitude ratio l*|alpha|/|y| versus frequency, vacuum, beta = 1."""

from __future__ import annotations

import functools
import math
import pathlib

import numpy as np

from trainss import bands, dispersion, preset
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "fig04a"
TITLE = "Phase and group velocities and amplitude ratio versus frequency, vacuum, beta = 1"

PARAMS = preset("sakuma2008-table1-vacuum", beta=1.0, k_theta=3.0e7)
BANDS = "the-articulated-car-bands-of-figs-3-5"
BAND_NOTE = ("the paper's beta = 1 bands (0.71-0.73, 1.26-1.73 Hz) are not those of Table 1 (Mode 1's edges "
             "cannot depend on beta); c_ph,min = 2 l_car f_max follows the band edge")


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    k = np.linspace(1e-3, math.pi, 3000)
    disp = dispersion(PARAMS, k)
    b = bands(PARAMS).bands

    fig, (ax_v, ax_r) = new_figure(2, 1, figsize=(7, 7))
    for branch, label, colour in ((0, "Mode 1", "C0"), (2, "Mode 2", "C1")):
        f = disp.f_hz[:, branch]
        ax_v.plot(f, disp.phase_velocity[:, branch], color=colour, label=f"{label} c_ph")
        ax_v.plot(f, disp.group_velocity[:, branch], "--", color=colour, label=f"{label} c_gp")
        ax_r.plot(f, disp.amplitude_ratio[:, branch], color=colour, label=label)
    ax_v.set_yscale("log")
    ax_v.set_ylim(0.1, 1e4)
    ax_v.set_ylabel("velocity [m/s]")
    ax_r.set_yscale("log")
    ax_r.set_ylabel("l* |alpha| / |y| [1]")
    ax_r.set_ylim(1e-4, 1e4)
    for ax in (ax_v, ax_r):
        ax.set_xlabel("f [Hz]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small", ncol=2)
    ax_v.set_title("Fig. 4(a): vacuum, beta = 1, all springs (k_theta = 3.0e7 N m/rad)")
    save(fig, out_dir / "fig04a.png")

    ratio1 = disp.amplitude_ratio[:, 0]
    ratio2 = disp.amplitude_ratio[:, 2]
    # the paper: Mode 1's c_ph falls "from 1.0e3 m/s at 0.71 Hz" (its lower band edge)
    phase1 = disp.phase_velocity[:, 0]
    f_at_1000 = float(np.interp(1000.0, phase1[::-1], disp.f_hz[::-1, 0]))
    edge = functools.partial(Check.quantitative, note=BAND_NOTE, see=BANDS)
    return [
        edge(FIGURE, "Mode 1 band lower edge", "0.71", b[0].f_min_hz, "Hz"),
        edge(FIGURE, "Mode 1 band upper edge", "0.73", b[0].f_max_hz, "Hz"),
        edge(FIGURE, "Mode 2 band lower edge", "1.26", b[1].f_min_hz, "Hz"),
        edge(FIGURE, "Mode 2 band upper edge", "1.73", b[1].f_max_hz, "Hz"),
        edge(FIGURE, "Mode 1 minimum phase velocity (k = pi)", "37", b[0].cph_min_mps, "m/s"),
        edge(FIGURE, "Mode 2 minimum phase velocity (k = pi)", "87", b[1].cph_min_mps, "m/s"),
        Check.quantitative(FIGURE, "Mode 1 mid-band (maximum) group velocity", "1.4", b[0].cgp_max_mps, "m/s",
                           approximate=True, note="'approximately 1.4 m/s', read off a log axis of the "
                           "paper's beta = 1 data, whose bands differ from Table 1's", see=BANDS),
        Check.quantitative(FIGURE, "Mode 2 mid-band (maximum) group velocity", "36", b[1].cgp_max_mps, "m/s",
                           approximate=True, note="'approximately 36 m/s', read off a log axis; the "
                           "paper's Mode 2 band (0.47 Hz wide) is 5 % narrower than the model's (0.50 Hz)",
                           see=BANDS),
        Check.qualitative(FIGURE, "Mode 1 amplitude ratio l|alpha|/|y|, largest in band",
                          "the amplitude ratio of the lower frequency band is quite small (<= 1e-2), or "
                          "equivalently y >> l alpha", float(np.max(ratio1)), bool(np.max(ratio1) <= 1e-2), "1",
                          criterion="largest l*|alpha|/|y| in the band <= 1e-2, as printed",
                          note="the printed bound is exceeded 2.5 times mid-band (the ends of the band are pure "
                               "translation); translation still dominates, y >> l alpha", see=BANDS),
        Check.qualitative(FIGURE, "Mode 2 amplitude ratio l|alpha|/|y|, smallest in band",
                          "the amplitude ratio of the higher frequency band is quite large (>= 1e2), or "
                          "equivalently y << l alpha", float(np.min(ratio2)), bool(np.min(ratio2) >= 1e2), "1",
                          criterion="smallest l*|alpha|/|y| in the band >= 1e2, as printed",
                          note="yaw dominant throughout Mode 2's band"),
        Check.quantitative(FIGURE, "frequency where Mode 1's c_ph = 1e3 m/s", "0.71", f_at_1000, "Hz",
                           note="c_ph grows without bound toward the in-phase edge, so 1e3 m/s sits at the "
                                "band's lower edge; " + BAND_NOTE, see=BANDS),
        Check.not_comparable(FIGURE, "agreement with Manabe's (2002) solution",
                             "the phase and group velocities of the present solutions agree very well with "
                             "those of Manabe's (2002)",
                             "Manabe's solution is not available to us; the paper's beta = 1 bands suggest its "
                             "data differ from Table 1's", see=BANDS),
    ]


if __name__ == "__main__":
    script_main(run)
