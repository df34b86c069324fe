"""Dampers for ride comfort under random buffeting, against the sinusoid-peak optimum (Table 2).

Table 2's damping budget (support dampers 7.66e4 N s/m on every car) is
redistributed over the support and coupler dampers (uniform values, symmetric
about the train's middle so that the train can run both ways) twice: against
the worst W_d-weighted RMS floor acceleration of any car and floor point under
random buffeting at train speeds 60-120 m/s (`design_dampers(...,
objective="comfort")`), and against the peak sinusoid response near c_ph,min
(the default design, lambda_E = 50 m). Each optimum is then judged by the
other's measure, and the 5-car optimum's damper values are put on a 16-car
train. The comfort design is verified against `buffeting_response` (the numpy
path) and a simulated record; an independent scan along the budget checks that
it is a minimum.

Part 2 has no comfort or random-load design: every result row is context.
"""

from __future__ import annotations

import pathlib

import numpy as np

from trainss import BuffetingForce, TravellingForce, buffeting_response, design_dampers, preset, steady_state
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "comfort-design"
TITLE = "Dampers for comfort under random buffeting against the sinusoid-peak optimum (Table 2)"

SIGMA = 0.1           # 1/s: the stability margin of both designs
DESIGN_SPEEDS = (60.0, 80.0, 100.0, 120.0)


def _worst(result) -> np.ndarray:
    """The largest a_Wd RMS of any car and floor point at each speed."""
    return result.a_wd_rms_mps2.max(axis=(1, 2))


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    table2 = preset("sakuma2008-table2")
    assert not isinstance(table2.car_length, tuple)  # Table 2's cars are alike: one length
    field = BuffetingForce()
    sinusoid = TravellingForce(wavelength=2 * table2.car_length)
    design_speeds = np.array(DESIGN_SPEEDS[::3] if fast else DESIGN_SPEEDS)
    comfort = design_dampers(table2, field,
                             objective="comfort", speeds=design_speeds, sigma=SIGMA, starts=1, ties="mirror")
    peak = design_dampers(table2, sinusoid, sigma=SIGMA, ties="mirror")
    designs = {"Table 2 dampers": table2, "sinusoid-peak optimum": peak.params.replace(U=table2.U),
               "comfort optimum": comfort.params.replace(U=table2.U)}
    styles = {"Table 2 dampers": "k--", "sinusoid-peak optimum": "C0-", "comfort optimum": "C3-"}

    speeds = np.arange(40.0, 141.0, 10.0 if fast else 5.0)
    long = {name: p.replace(n_cars=16) for name, p in designs.items()}
    short_curves = {name: buffeting_response(p, field, speeds) for name, p in designs.items()}
    long_curves = {name: buffeting_response(p, field, speeds) for name, p in long.items()}
    force_speeds = np.linspace(10.0, 70.0, 121 if fast else 301)
    peaks = {name: np.abs(steady_state(p, sinusoid, force_speeds).y_hat).max(axis=1) for name, p in designs.items()}

    fig, axes = new_figure(2, 2, figsize=(11.0, 8.0))
    (a, b), (c, d) = axes
    for name in designs:
        a.plot(speeds, _worst(short_curves[name]), styles[name], label=name)
        b.plot(speeds, _worst(long_curves[name]), styles[name], label=name)
        c.plot(force_speeds, 1e3 * peaks[name], styles[name], label=name)
        at_120 = long_curves[name].a_wd_rms_mps2[list(speeds).index(120.0)].max(axis=1)
        d.plot(np.arange(1, 17), at_120, styles[name], marker="o", ms=3, label=name)
    for ax in (a, b):
        ax.axvspan(design_speeds[0], design_speeds[-1], color="0.9", zorder=0, label="comfort design speeds")
        ax.set_xlabel("train speed U [m/s]")
        ax.set_ylabel("worst $a_{W_d}$ RMS (any car, floor point) [m/s$^2$]")
    a.set_title("5 cars (the design)")
    b.set_title("16 cars, the same damper values")
    c.axvspan(*peak.band_mps, color="0.9", zorder=0, label="sinusoid design band")
    c.set_xlabel("force speed $V_E$ [m/s]  (sinusoid, $\\lambda_E$ = 50 m, U = 102.3 m/s)")
    c.set_ylabel("largest lateral car amplitude [mm]")
    c.set_title("the paper's travelling sinusoid")
    d.set_xlabel("car")
    d.set_ylabel("$a_{W_d}$ RMS, worst floor point [m/s$^2$]")
    d.set_title("16 cars at U = 120 m/s, head to tail")
    for ax in (a, b, c, d):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7.5)
    save(fig, out_dir / f"{FIGURE}.png", dpi=120)

    # an independent scan: move damping between c_eta and c_theta along the budget line, numpy only
    optimum = comfort.optimum
    arm2 = (table2.car_length / 2) ** 2
    budget_couplers = optimum["c_eta"] + optimum["c_theta"] / arm2
    scan = []
    share_at_optimum = optimum["c_eta"] / budget_couplers
    shares = np.concatenate([np.linspace(0.0, 1.0, 5 if fast else 11),
                             share_at_optimum * (1 + np.array([-0.05, -0.01, 0.01, 0.05]))])
    for share in np.clip(shares, 0.0, 1.0):
        c_eta = share * budget_couplers
        train = comfort.params.replace(c_eta=c_eta, c_theta=(budget_couplers - c_eta) * arm2)
        result = buffeting_response(train, field, design_speeds)
        if np.max(result.spectral_abscissa) <= -SIGMA * (1 - 1e-6):
            scan.append(_worst(result).max())
    scan_ratio = float(min(scan) / comfort.peak_response_m)

    v = comfort.verification
    assert v is not None  # verify=True (the default)
    base = _worst(short_curves["Table 2 dampers"])
    in_band = (speeds >= design_speeds[0]) & (speeds <= design_speeds[-1])
    band_worst = {name: float(_worst(curve)[in_band].max()) for name, curve in short_curves.items()}
    long_band = {name: float(_worst(curve)[in_band].max()) for name, curve in long_curves.items()}
    sinus_peak = {name: float(p.max()) for name, p in peaks.items()}
    per_car = long_curves["comfort optimum"].a_wd_rms_mps2[list(speeds).index(120.0)].max(axis=1)
    ends_over_middle = max(per_car[0], per_car[-1]) / per_car[7]

    def values(design) -> str:
        o = design.optimum
        return (f"c_f = c_b = {o['c_f']:.3g} N s/m, c_eta = {o['c_eta']:.3g} N s/m, "
                f"c_theta = {o['c_theta']:.3g} N m s/rad")

    return [
        Check.context(FIGURE, "comfort optimum: worst a_Wd RMS over 60-120 m/s / Table 2's",
                      band_worst["comfort optimum"] / band_worst["Table 2 dampers"], "1",
                      note=f"{values(comfort)} (same budget, {comfort.budget:.4g} N s/m); the support damping moves "
                           "into the couplers, chiefly the yaw (c_theta) dampers that act on the car ends, where the "
                           f"yaw dominates; spectral abscissa {comfort.spectral_abscissa:.3f} 1/s (margin -{SIGMA})"),
        Check.context(FIGURE, "sinusoid-peak optimum: worst a_Wd RMS over 60-120 m/s / Table 2's",
                      band_worst["sinusoid-peak optimum"] / band_worst["Table 2 dampers"], "1",
                      note=f"{values(peak)}; designed for the sinusoid near c_ph,min "
                           f"({peak.band_mps[0]:.1f}-{peak.band_mps[1]:.1f} m/s), it helps comfort less"),
        Check.context(FIGURE, "comfort optimum: sinusoid peak amplitude (10-70 m/s) / Table 2's",
                      sinus_peak["comfort optimum"] / sinus_peak["Table 2 dampers"], "1",
                      note="the sinusoid-peak optimum's: "
                           f"{sinus_peak['sinusoid-peak optimum'] / sinus_peak['Table 2 dampers']:.3f}. "
                           "With little support damping the comfort design leaves Mode 1 (0.6 Hz) nearly undamped, "
                           "and the sinusoid at c_ph,min excites it; the log-normal band (our choice, s = 0.25 "
                           "around f_E = 2.9 Hz at 102.3 m/s) hardly reaches 0.6 Hz. A broader spectrum would "
                           "change this trade"),
        Check.context(FIGURE, "16 cars with the comfort optimum's values: worst a_Wd RMS over 60-120 m/s / Table 2's",
                      long_band["comfort optimum"] / long_band["Table 2 dampers"], "1",
                      note="sinusoid-peak values: "
                           f"{long_band['sinusoid-peak optimum'] / long_band['Table 2 dampers']:.3f}; "
                           "the uniform values carry over: the 16-car train's cars behave as the 5-car train's"),
        Check.context(FIGURE, "16 cars with the comfort optimum's values, 120 m/s: end cars / middle car a_Wd RMS",
                      float(ends_over_middle), "1",
                      note="the end cars have one coupler, the others two: once the damping sits in the couplers "
                           "the head and tail cars stand out (with Table 2's support dampers they do not); a "
                           "per-car design would put more damping on them"),
        Check.context(FIGURE, "Table 2 dampers: worst a_Wd RMS at 120 m/s, 5 cars",
                      float(base[list(speeds).index(120.0)]), "m/s^2",
                      note="any car and floor point (front support, centre, rear support)"),
        Check.verification(FIGURE, "comfort design: CasADi vs numpy on the same quadrature nodes (max rel. diff.)",
                           v.casadi_vs_numpy, 0.0, "1", atol=1e-9, note="one assembly of the equations, two solvers"),
        Check.verification(FIGURE, "comfort design: converged response over 41 speeds / design value, minus 1",
                           v.fine_grid_excess, 0.0, "1", atol=1e-2,
                           note=f"buffeting_response on its own grid at every speed of {comfort.band_mps[0]:g}-"
                                f"{comfort.band_mps[1]:g} m/s against the quadrature the NLP used "
                                f"({comfort.refinements} refinement(s))"),
        Check.verification(FIGURE, "comfort design: simulated 600 s record vs spectral a_Wd RMS (rel. diff.)",
                           v.simulation_vs_steady_state, passed=v.simulation_vs_steady_state < v.simulation_tolerance,
                           criterion=f"within four standard deviations of a sample RMS ({v.simulation_tolerance:.3f})",
                           note="the worst car and floor point at the worst speed"),
        Check.verification(FIGURE, "best of a scan of c_eta : c_theta along the coupler budget / comfort optimum",
                           scan_ratio, passed=scan_ratio >= 1 - 1e-3,
                           criterion="ratio >= 1 - 1e-3: the numpy scan finds nothing better",
                           note=f"{len(scan)} of {shares.size} points meet the margin ({SIGMA} 1/s at every design "
                                "speed); the supports stay at the optimum's"),
    ]


if __name__ == "__main__":
    script_main(run)
