"""Part 2 Fig. 18: maximum lateral response of car 3 versus force speed, 0.01-100 m/s (Table 3).

Two curves per wavelength: the steady-state amplitude on the 0.01 m/s grid of
the issue (refined at the peaks: the aerodynamic damping is ~1e-4) and, as
the paper draws, the maximum over a simulated window from rest (150 s). Both
Table 3's lambda_E = 100 m and lambda_E = 2 l_car = 50 m, where c_ph,min lives,
are computed; a second PNG maps the free-wave critical speeds over wavelength.
The resonant amplitudes exceed the tunnel clearance (outside the linear model).
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from trainss import TravellingForce, preset, resonance_speeds, resonance_sweep
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "fig18"
TITLE = "Maximum response of car 3 versus V_E (Table 3): lambda_E = 100 m and 2 l_car"

CAR = 3
WINDOW_S = 150.0
MUCH_LARGER = 10.0  # "considerably larger": ten times the median amplitude
AT = 0.01  # "at V_E ~ c_ph,min": the peak within 1 % of the model's own c_ph,min
TABLE3 = "the-100-m-wavelength-of-table-3"
CPH = "the-minimum-phase-velocity"


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    params = preset("sakuma2008-table3")
    step = 0.05 if fast else 0.01  # m/s; the peaks are refined either way
    speeds = np.arange(1, int(round(100 / step)) + 1) * step
    window = np.linspace(0.0, WINDOW_S, 1501)
    simulated = np.arange(1.0 if fast else 0.5, 100.01, 1.0 if fast else 0.5)
    c_ph_min = float(resonance_speeds(params, [2 * params.car_length]).speeds[0, 0])
    fig, axes = new_figure(2, 1, figsize=(7.0, 8.0))
    checks = []
    for ax, wavelength in zip(axes, (100.0, 50.0)):
        force = TravellingForce(wavelength=wavelength)
        sweep = resonance_sweep(params, force, speeds, car=CAR)
        transient = resonance_sweep(params, force, simulated, car=CAR, refine=False, timepts=window)
        sweep_with_window = dataclasses.replace(sweep, transient_speeds=transient.transient_speeds,
                                                transient_maximum=transient.transient_maximum)
        sweep_with_window.plot(ax=ax)
        ax.axvline(c_ph_min, color="k", ls="-.", lw=0.8, label=f"c_ph,min = {c_ph_min:.2f} m/s (lambda = 50 m)")
        ax.get_legend().remove()  # one legend for both panels, below them
        ax.set_xlim(0, 100)
        crit = sweep.resonance_speeds
        off_peak = np.median(sweep.amplitude)
        best_window = float(simulated[np.argmax(transient.transient_maximum)])
        uniform = np.abs(resonance_sweep(params, force, speeds, car=CAR, refine=False).amplitude).max()
        warning = sweep_with_window.warning
        name = f"lambda_E = {wavelength:g} m"
        where = TABLE3 if wavelength == 100.0 else CPH
        checks += [
            Check.quantitative(
                FIGURE, f"{name}: speed of the highest steady peak", "37", sweep.peak_speed, "m/s", approximate=True,
                note=("Table 3's wavelength: the force meets Mode 1 at k_E = pi/2, so the peak sits at f_n lambda_E "
                      "with f_n ~ 0.69 Hz, not at c_ph,min" if wavelength == 100.0 else
                      "lambda_E = 2 l_car: the peak is c_ph,min of this model (35.35 m/s with Table 3 in air); the "
                      "paper's ~37 m/s is its beta = 1 Fig. 3 reading (band edge 0.73 Hz)"), see=where,
                warning=warning),
            Check.qualitative(
                FIGURE, f"{name}: highest peak at the model's c_ph,min", "the amplitude of the response to the force "
                "is a maximum for waves travelling at V_E ~ c_ph,min", sweep.peak_speed / c_ph_min,
                abs(sweep.peak_speed / c_ph_min - 1) <= AT, "1",
                criterion=f"the highest peak within {AT:.0%} of the model's c_ph,min ({c_ph_min:.2f} m/s)",
                note="peak speed over c_ph,min; the five-car train's resonance sits 0.3 % below the infinite "
                     "train's", see=where, warning=warning),
            Check.context(FIGURE, f"{name}: nearest free-wave critical speed",
                          float(crit[np.argmin(np.abs(crit - sweep.peak_speed))]) if crit.size else None, "m/s",
                          note="critical_speeds: (omega_E, k_E) on a branch of the dispersion relation; all in "
                               "range: " + ", ".join(f"{v:.3f}" for v in crit)),
            Check.qualitative(
                FIGURE, f"{name}: highest peak over the median amplitude", "this maximum is considerably larger than "
                "that for the other travelling wave speeds", float(sweep.peak_amplitude / off_peak),
                sweep.peak_amplitude / off_peak >= MUCH_LARGER, "1", criterion=f"ratio >= {MUCH_LARGER:g}",
                note=f"steady peak {sweep.peak_amplitude:.3g} m", warning=warning),
            Check.context(FIGURE, f"{name}: refined peak over the largest on the uniform grid",
                          float(sweep.peak_amplitude / uniform), "1",
                          note=f"how much of the peak a uniform {step:g} m/s grid misses (damping ratio ~1e-4)"),
            Check.quantitative(
                FIGURE, f"{name}: speed of the largest max over a {WINDOW_S:g} s window", "37", best_window, "m/s",
                approximate=True, note=f"the paper's Fig. 18 quantity, on a {simulated[1] - simulated[0]:g} m/s grid; "
                                       "a finite window broadens the peak", see=where, warning=warning),
        ]
    fig.legend(*axes[1].get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize="small")
    save(fig, out_dir / "fig18.png", dpi=100)

    wavelengths = np.linspace(10.0, 200.0, 381)
    fig, ax = new_figure(figsize=(6.4, 4.0))
    resonance_speeds(params, wavelengths).plot(ax=ax)
    for lam in (50.0, 100.0):
        ax.axvline(lam, color="0.5", ls=":", lw=1)
    ax.axhline(37.0, color="C3", ls="--", lw=0.8, label="paper's 37 m/s")
    ax.set_ylim(0, 150)
    ax.legend(fontsize="small")
    ax.set_title("free-wave resonance (the paper's critical) speeds of Table 3 versus lambda_E", fontsize=9)
    save(fig, out_dir / "fig18_critical_speeds.png", dpi=100)
    principal = wavelengths >= 50.0  # |k_E| <= pi: the phase velocity of Section 2
    minimum = resonance_speeds(params, wavelengths[principal]).speeds[:, 0]
    checks.append(Check.quantitative(
        FIGURE, "lowest Mode 1 critical speed, lambda_E >= 2 l_car (c_ph,min)", "37", float(np.nanmin(minimum)), "m/s",
        approximate=True, note=f"at lambda_E = {wavelengths[principal][np.nanargmin(minimum)]:.1f} m; shorter "
                               "wavelengths alias to |k_E| <= pi and resonate at lower V_E = f lambda_E "
                               "(lambda_E = 50/3 m meets Mode 1 near 11.8 m/s)", see=CPH))
    return checks


if __name__ == "__main__":
    script_main(run)
