"""Part 2 Fig. 17: response of car 3 to a force at the minimum phase velocity and at 90 m/s (Table 3).

Table 3 lists lambda_E = 100 m, but the minimum phase velocity c_ph,min of
Mode 1 belongs to lambda = 2 l_car = 50 m (docs/paper-notes.md, "The 100 m
wavelength of Table 3"). Both are computed here, at the paper's V_E = 37 m/s
and 90 m/s and at this model's own resonant speeds. The paper gives no
simulated duration; we show 0-150 s (tau = 0-292 with its Table-3 scale
k0 = 1e4 N/m). Without mechanical damping the resonant responses grow beyond
the tunnel clearance: outside the linear model, and marked so.
"""

from __future__ import annotations

import pathlib

import numpy as np

from trainss import TravellingForce, paper_k0, preset, resonance_speeds, resonance_sweep, simulate
from trainss._validity import tunnel_clearance, validity_warning
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main
from trainss.plots import mark_clearance
from trainss.response import paper_time_step

FIGURE = "fig17"
TITLE = "Response at V_E = c_ph,min and at 90 m/s (Table 3; lambda_E = 100 m and 2 l_car)"

WINDOW_S = 150.0
CAR = 3
GROWS = 2.0  # "greatly increases with time": the last third at least twice the first
MUCH_SMALLER = 0.5  # "considerably smaller": at most half
TABLE3 = "the-100-m-wavelength-of-table-3"
CPH = "the-minimum-phase-velocity"


def growth(y: np.ndarray, t: np.ndarray) -> float:
    """max |y| over the last third of the window over the first third."""
    third = t[-1] / 3
    return float(np.abs(y[t >= 2 * third]).max() / np.abs(y[t <= third]).max())


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    params = preset("sakuma2008-table3")
    clearance = tunnel_clearance(params)
    t = np.linspace(0.0, WINDOW_S, 3001)
    fig, axes = new_figure(3, 2, figsize=(10, 8.5), sharex=True)
    checks = []
    for col, wavelength in enumerate((100.0, 50.0)):
        crit = resonance_speeds(params, [wavelength]).speeds[0]
        peak = resonance_sweep(params, TravellingForce(wavelength=wavelength),
                               np.arange(0.5 * crit[0], 1.2 * crit[0], 0.05), car=CAR).peak_speed
        runs, warnings = {}, {}
        for row, (label, speed) in enumerate((("paper's c_ph,min", 37.0), ("finite-train resonance", peak),
                                              ("paper's other speed", 90.0))):
            y = np.asarray(simulate(params, TravellingForce(wavelength=wavelength, speed=speed), t).outputs)
            runs[label] = y[2 * (CAR - 1)]
            warnings[label] = validity_warning(float(np.abs(runs[label]).max()), clearance,
                                               what=f"y[{CAR}] over {WINDOW_S:g} s")
            ax = axes[row, col]
            ax.plot(t, 1e3 * runs[label], lw=0.7)
            if warnings[label]:
                mark_clearance(ax, clearance, scale=1e3, both_sides=True)
                ax.legend(fontsize="x-small", loc="upper left")
            ax.set_title(rf"$\lambda_E$ = {wavelength:g} m, $V_E$ = {speed:.2f} m/s ({label})", fontsize=8)
            ax.set_ylabel(f"y[{CAR}] [mm]")
            ax.grid(True, alpha=0.3)
        grows_37 = growth(runs["paper's c_ph,min"], t)
        grows_peak = growth(runs["finite-train resonance"], t)
        smaller_90 = float(np.abs(runs["paper's other speed"]).max() / np.abs(runs["paper's c_ph,min"]).max())
        name = f"lambda_E = {wavelength:g} m"
        checks += [
            Check.quantitative(
                FIGURE, f"{name}: Mode 1 critical speed (free wave at k_E)", "37", float(crit[0]), "m/s",
                approximate=True,
                note="the paper's 37 m/s is c_ph,min = 2 l_car f_max, which needs lambda_E = 50 m; at 100 m the force "
                     "meets Mode 1 at k = pi/2, at about twice that speed" if wavelength == 100.0 else
                     "c_ph,min with Table 3 (air): 35.35 m/s; in vacuum 35.57; the paper reads ~37 off its beta = 1 "
                     "Fig. 3, whose band edge 0.73 Hz gives 36.5 m/s",
                see=TABLE3 if wavelength == 100.0 else CPH),
            Check.qualitative(
                FIGURE, f"{name}: growth of y3 at V_E = 37 m/s (last/first third)", "it is apparent from Fig. 17(a) "
                "that the amplitude of car displacements greatly increases with time", grows_37, grows_37 >= GROWS,
                "1", criterion=f"largest |y3| in the last third of {WINDOW_S:g} s >= {GROWS:g} x that in the first",
                note="at 37 m/s the model is off every resonance (f_E = 37/lambda_E is outside the finite train's Mode "
                     "1 frequencies 0.687-0.705 Hz, or 4.7 % above c_ph,min), so it beats instead of growing",
                see=TABLE3 if wavelength == 100.0 else CPH, warning=warnings["paper's c_ph,min"]),
        ]
        if wavelength == 50.0:
            checks.append(Check.qualitative(
                FIGURE, f"{name}: growth at the model's own c_ph,min", "the response of the train can be considerably "
                "amplified when the speed of the travelling force coincides with the minimum phase velocity of "
                "travelling waves in the train", grows_peak, grows_peak >= GROWS, "1",
                criterion=f"last third >= {GROWS:g} x the first, at the five-car train's resonance near c_ph,min",
                note=f"V_E = {peak:.3f} m/s; linear growth over the window: aerodynamic damping ratios are 1e-4 to "
                     "1e-3", see=CPH, warning=warnings["finite-train resonance"]))
        else:
            checks.append(Check.context(
                FIGURE, f"{name}: growth at the model's own resonance (k_E = pi/2)", grows_peak, "1",
                note=f"V_E = {peak:.3f} m/s, not a c_ph,min resonance: the paper has no statement about it",
                see=TABLE3, warning=warnings["finite-train resonance"]))
        checks += [
            Check.qualitative(
                FIGURE, f"{name}: max |y3| at 90 m/s over max at 37 m/s", "the response to the force travelling at "
                "V_E = 90 m/s ... is considerably smaller than that for V_E = 37 m/s", smaller_90,
                smaller_90 <= MUCH_SMALLER, "1", criterion=f"ratio <= {MUCH_SMALLER:g}",
                note="at 100 m, 90 m/s is nearer the model's resonance (69.8 m/s) than 37 m/s is"
                if wavelength == 100.0 else "", see=TABLE3 if wavelength == 100.0 else ""),
            Check.context(FIGURE, f"{name}: max |y3| at the model's resonance over max at 37 m/s",
                          float(np.abs(runs["finite-train resonance"]).max() / np.abs(runs["paper's c_ph,min"]).max()),
                          "1", note=f"over {WINDOW_S:g} s from rest", warning=warnings["finite-train resonance"]),
        ]
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    save(fig, out_dir / "fig17.png", dpi=100)
    dt = paper_time_step(params, k0=paper_k0("sakuma2008-table3"))
    checks.append(Check.context(FIGURE, "the paper's RK4 step with Table 3's k0 = 1e4 N/m", dt, "s",
                                note="0.01 in tau = Omega0 t, Omega0 = 1.946 1/s; the curves above use the exact "
                                     "integrator", see="two-reference-stiffnesses-k0"))
    return checks


if __name__ == "__main__":
    script_main(run)
