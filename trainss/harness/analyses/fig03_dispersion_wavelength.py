"""Part 2 Fig. 3: dimensional dispersion f(lambda) and c_ph, c_gp of the train in vacuum (beta = 1)."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from trainss import bands, dispersion, preset
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "fig03"
TITLE = "Dispersion relation versus wavelength, vacuum, articulated cars (beta = 1)"

PARAMS = preset("sakuma2008-table1-vacuum", beta=1.0, k_theta=3.0e7)
BANDS = "the-articulated-car-bands-of-figs-3-5"
BAND_NOTE = ("the paper's beta = 1 bands (0.71-0.73, 1.26-1.73 Hz) come from other data than Table 1's: "
             "Mode 1's edges, pure translations, cannot move from 0.69-0.71 Hz (beta = 0.72) when beta does")
IN_PHASE_SHARE = 0.1  # "in phase": in the tenth of the band nearest its k = 0 edge


def _aliased_k(wavelength: np.ndarray, car_length: float) -> np.ndarray:
    """Phase change per car of a wave of given wavelength, folded into [-pi, pi]."""
    k = 2 * math.pi * car_length / wavelength
    return np.angle(np.exp(1j * k))


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    car = PARAMS.car_length
    assert not isinstance(car, tuple)  # the preset's cars are alike: one length
    wavelength = np.geomspace(5.0, 2000.0, 6000)
    disp = dispersion(PARAMS, np.abs(_aliased_k(wavelength, car)))
    b = bands(PARAMS).bands

    fig, (ax_f, ax_v) = new_figure(2, 1, sharex=True, figsize=(7, 7))
    for branch, label, colour in ((0, "Mode 1", "C0"), (2, "Mode 2", "C1")):
        ax_f.plot(wavelength, disp.f_hz[:, branch], color=colour, label=label)
        # the phase velocity of the wave of this wavelength, f lambda (aliases included: the speed at
        # which a force of wavelength lambda must travel to excite it), not that of its folded k
        ax_v.plot(wavelength, disp.f_hz[:, branch] * wavelength, color=colour, label=f"{label} c_ph = f lambda")
        ax_v.plot(wavelength, np.abs(disp.group_velocity[:, branch]), "--", color=colour,
                  label=f"{label} |c_gp|")
    for n in range(1, 6):
        ax_f.axvline(2 * car / n, color="0.7", lw=0.7, ls=":")
    ax_f.set_ylabel("f [Hz]")
    ax_v.set_ylabel("velocity [m/s]")
    ax_v.set_yscale("log")
    ax_v.set_ylim(1e-1, 1e4)
    ax_v.set_xscale("log")
    ax_v.set_xlabel("wavelength lambda [m] (dotted: 50/n m)")
    ax_f.set_title("Fig. 3: vacuum, beta = 1, Table 1 with k_theta = 3.0e7 N m/rad")
    for ax in (ax_f, ax_v):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small", ncol=2 if ax is ax_v else 1)
    save(fig, out_dir / "fig03.png")

    # peaks and valleys of Mode 1's f(lambda): antiphase (k = pi, peak) at lambda = 2 l_car / n for odd n,
    # in phase (k = 2 pi = 0, valley) for even n: the paper's "peaks and valleys at lambda_n = 50/n m"
    f1 = disp.f_hz[:, 0]
    interior = np.arange(1, wavelength.size - 1)
    extreme = interior[(np.diff(np.sign(np.diff(f1))) != 0) & (wavelength[interior] > 8.0)]
    extrema = sorted((float(wavelength[i]) for i in extreme), reverse=True)[:5]
    long_f = disp.f_hz[wavelength >= 400.0]
    checks = [
        Check.quantitative(FIGURE, "Mode 1 lower band edge (in phase, k = 0)", "0.71", b[0].f_min_hz, "Hz",
                           note=BAND_NOTE, see=BANDS),
        Check.quantitative(FIGURE, "Mode 1 upper band edge (antiphase, k = pi)", "0.73", b[0].f_max_hz, "Hz",
                           note=BAND_NOTE, see=BANDS),
        Check.quantitative(FIGURE, "Mode 2 lower band edge", "1.26", b[1].f_min_hz, "Hz", note=BAND_NOTE,
                           see=BANDS),
        Check.quantitative(FIGURE, "Mode 2 upper band edge", "1.73", b[1].f_max_hz, "Hz", note=BAND_NOTE,
                           see=BANDS),
    ]
    for n, found in enumerate(extrema, start=1):
        kind = "peak (antiphase)" if n % 2 else "valley (in phase)"
        checks.append(Check.quantitative(
            FIGURE, f"wavelength of f extremum {n}: {kind}", 2 * car / n, found, "m", rtol=0.01,
            note="the paper's lambda_n = 50/n m, with its 50 m good to +-0.5 m (1 %); aliases of the antiphase "
                 "and in-phase waves: a train samples a wave once per car"))
    for mode, branch, band in ((1, 0, b[0]), (2, 2, b[1])):
        share = (long_f[:, branch] - band.f_min_hz) / band.width_hz  # 0 at the in-phase edge, 1 at antiphase
        checks.append(Check.qualitative(
            FIGURE, f"lambda >= 400 m: Mode {mode} in phase", "the maximum wavelength of the train "
            "(lambda >= 400 m = 16 L_car) corresponds to the 'in-phase' patterns of Modes 1 and 2",
            float(share.max()), bool(share.max() <= IN_PHASE_SHARE), "1",
            criterion=f"every wave of lambda >= 400 m lies in the {IN_PHASE_SHARE:.0%} of the band nearest its "
                      "in-phase (k = 0) edge",
            note="largest position in the band (0 = in phase, 1 = antiphase), at 400 m; the phase change per "
                 "car there is 2 pi 25/400 = 22.5 deg"))
    return checks


if __name__ == "__main__":
    script_main(run)
