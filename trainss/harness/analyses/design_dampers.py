"""Damper design study: Table 2's train against the force at c_ph,min.

The travelling force of wavelength lambda_E = 2 l_car = 50 m puts adjacent cars
in antiphase, the pattern of the slowest free wave (k = pi); its speed is swept
over c_ph,min +- 10 %. The support and coupler dampers are redistributed under
Table 2's own damping budget (5 cars x 2 x 7.66e4 N s/m) with a stability
margin, uniformly and car by car; the peak-response and H2 designs are
compared, the trade-off with the budget is mapped, and the root locus versus
the coupler damper and the Bode plot of y[3]/Fy[3] show why it works.

Part 2 has no damper design: the rows compare with the paper only where it
states a number (c_ph,min); the rest are this model's results, with notes.
"""

from __future__ import annotations

import pathlib

import control
import numpy as np

from trainss import TravellingForce, damper_locus, design_dampers, pareto_front, plant, preset
from trainss.design import design_band
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main
from trainss.plots import plot_damper_bode, plot_damper_locus, plot_pareto_front
from trainss.response import steady_state

FIGURE = "design"
TITLE = "Damper design: minimum peak response near c_ph,min (Table 2 train)"

_SIGMA = 0.1  # 1/s: every mode decays at least as fast as exp(-0.1 t)


def _peak_curve(params, force, speeds):
    return steady_state(params, force, speeds).y_amplitude.max(axis=1)


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    params = preset("sakuma2008-table2")
    assert not isinstance(params.car_length, tuple)  # Table 2's cars are alike: one length
    force = TravellingForce(wavelength=2 * params.car_length)
    band = design_band(params)
    c_min = float(band.mean())

    uniform = design_dampers(params, force, sigma=_SIGMA)
    individual = design_dampers(params, force, layout="individual", sigma=_SIGMA)
    h2 = design_dampers(params, force, objective="h2", sigma=_SIGMA, starts=1)
    budget = uniform.budget
    front = pareto_front(params, budget * np.array([0.5, 1.0, 2.0] if fast else [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0]),
                         force, sigma=_SIGMA, starts=2)
    locus = damper_locus(params, "c_eta", np.linspace(0.0, 3.0e5, 121))

    # (a) response curves over a wider range of force speeds
    speeds = np.linspace(10.0, 70.0, 301)
    fig, ax = new_figure(figsize=(7.0, 4.2))
    ax.plot(speeds, 1e3 * _peak_curve(params, force, speeds), "k--", label="Table 2 dampers")
    for design, style, label in ((uniform, "C0-", "uniform optimum"), (individual, "C1-", "per-car optimum"),
                                 (h2, "C2:", "H2 optimum (uniform)")):
        ax.plot(speeds, 1e3 * _peak_curve(design.params, force, speeds), style,
                label=f"{label}: peak x{design.reduction_ratio:.3f}")
    ax.axvspan(*uniform.speeds_mps, color="0.88", zorder=0, label="design band c_ph,min +- 10 %")
    ax.set_xlabel("force speed $V_E$ [m/s]  ($\\lambda_E$ = 50 m)")
    ax.set_ylabel("largest lateral car amplitude [mm]")
    ax.set_title("Table 2 train, same total damping redistributed")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, out_dir / "design.png", dpi=120)

    fig, ax = new_figure(figsize=(6.4, 3.8))
    plot_pareto_front(front, ax=ax)
    ax.set_title("best peak response in the band versus damping budget")
    save(fig, out_dir / "design_pareto.png", dpi=120)

    fig, ax = new_figure(figsize=(6.4, 4.8))
    plot_damper_locus(locus, ax=ax)
    ax.set_title("root locus of the Table 2 train versus c_eta (0 to 3e5 N s/m; x: c_eta = 0)", fontsize="medium")
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [rad/s]")
    save(fig, out_dir / "design_locus.png", dpi=120)

    fig, axes = new_figure(2, 1, sharex=True, figsize=(6.4, 4.8))
    plot_damper_bode(*(plant(p)["y[3]", "Fy[3]"] for p in (params, individual.params)), ax=axes)
    axes[1].set_xlabel("omega [rad/s]")
    save(fig, out_dir / "design_bode.png", dpi=120)

    # independent check of a two-variable design: a grid along its (active) budget line
    pair = design_dampers(params, force, ["c_f", "c_eta"], sigma=_SIGMA, starts=2)
    assert pair.budget is not None  # budget="baseline" (the default): Table 2's own total
    line = []
    for c_f in np.linspace(0.0, pair.budget / params.n_cars, 61):
        train = params.replace(c_f=float(c_f), c_eta=float((pair.budget - params.n_cars * c_f)
                                                          / (params.n_cars - 1)))
        if np.max(control.poles(plant(train)).real) <= -_SIGMA:
            line.append(_peak_curve(train, force, pair.curve_speeds_mps).max())
    omega = np.logspace(np.log10(0.5), np.log10(30.0), 400)
    receptance = [np.abs(control.frequency_response(plant(p)["y[3]", "Fy[3]"], omega).magnitude).max()
                  for p in (params, individual.params)]
    v = uniform.verification
    assert v is not None  # verify=True (the default)
    assert h2.optimum_h2 is not None and h2.baseline_h2 is not None  # objective="h2"
    finite = np.isfinite(front.peak_response_m)
    monotone = bool(np.all(np.diff(front.peak_response_m[finite]) <= 1e-6 * front.peak_response_m[finite][:-1]))
    ratio = float(min(line) / pair.peak_response_m)
    return [
        Check.quantitative(FIGURE, "c_ph,min of Mode 1, Table 2 cars and flow, no dampers", "37", c_min, "m/s",
                           approximate=True,
                           note="the paper's '~37 m/s' is read off Fig. 3 (beta = 1, other data); the Table-1/2 cars "
                                "give 2 l_car f_max = 35.57 m/s in vacuum, and the flow at 102.3 m/s lowers it to "
                                "35.35 m/s. With Table 2's dampers included, Re(omega) would give 31.4 m/s: the band "
                                "is taken without dampers so that it does not move with the design",
                           see="the-minimum-phase-velocity"),
        Check.context(FIGURE, "Table 2 baseline: peak car amplitude in the band", uniform.baseline_peak_m, "m",
                      note="C_E = 0.06, U = 102.3 m/s; Table 2's support dampers give damping ratio ~0.47, so the "
                           "response peak sits at ~26 m/s, below the band"),
        Check.context(FIGURE, "uniform optimum (c_f, c_b, c_eta, c_theta): peak / baseline", uniform.reduction_ratio,
                      "1", note=f"c_f = {uniform.optimum['c_f']:.4g}, c_b = {uniform.optimum['c_b']:.4g}, "
                                f"c_eta = {uniform.optimum['c_eta']:.4g} N s/m, c_theta = "
                                f"{uniform.optimum['c_theta']:.3g} N m s/rad; same budget as Table 2: part of the "
                                "support damping moves into the couplers, which act on the relative motion of the "
                                "antiphase (k = pi) wave"),
        Check.context(FIGURE, "per-car/joint optimum: peak / baseline", individual.reduction_ratio, "1",
                      note=f"{sum(len(x) for x in individual.optimum.values())} variables; "
                           f"spectral abscissa {individual.spectral_abscissa:.3f} 1/s (margin -{_SIGMA})"),
        Check.context(FIGURE, "per-car optimum: peak |y[3]/Fy[3]| / baseline (Bode)",
                      float(receptance[1] / receptance[0]), "1",
                      note="the point receptance gets worse: the per-car design takes support damping off the middle "
                           "cars and damps the antiphase (k = pi) pattern of the travelling force through the "
                           "couplers; a single force on car 3 excites patterns the couplers hardly damp. The design "
                           "is specific to its load"),
        Check.context(FIGURE, "H2 optimum (Fy -> y): H2 / baseline H2", h2.optimum_h2 / h2.baseline_h2, "1",
                      note=f"its peak in the band is x{h2.reduction_ratio:.3f} of the baseline: the H2 norm weights "
                           "all frequencies and load patterns, the peak objective only the band's"),
        Check.verification(FIGURE, "best of a 61-point grid over (c_f, c_eta) / CasADi optimum", ratio,
                           passed=ratio >= 1 - 1e-6, criterion="ratio >= 1 - 1e-6: the grid finds nothing better",
                           note=f"an independent search on the budget line c_f + 0.8 c_eta = {pair.budget / 5:.4g} "
                                f"N s/m (c_b kept at 7.66e4; optimum c_f = {pair.optimum['c_f']:.4g}, c_eta = "
                                f"{pair.optimum['c_eta']:.4g} N s/m, peak x{pair.reduction_ratio:.4f})"),
        Check.verification(FIGURE, "CasADi amplitude vs numpy steady state at the optimum (max rel. diff.)",
                           v.casadi_vs_numpy, 0.0, "1", atol=1e-9, note="same equations (one assembly), two solvers"),
        Check.verification(FIGURE, "time simulation from rest vs steady state at the optimum's peak (rel. diff.)",
                           v.simulation_vs_steady_state, 0.0, "1", atol=1e-6,
                           note=f"exact (matrix-exponential) simulation over {v.simulated_duration_s:.0f} s"),
        Check.verification(FIGURE, "Pareto front non-increasing in the budget", str(monotone), passed=monotone,
                           criterion="each larger budget's best peak <= the smaller one's (1e-6 relative)",
                           note=f"{int(finite.sum())} of {front.budgets.size} budgets solved; statuses: "
                                f"{', '.join(sorted(set(front.statuses)))}"),
    ]

if __name__ == "__main__":
    script_main(run)
