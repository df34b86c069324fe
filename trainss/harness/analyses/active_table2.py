"""Active lateral suspension against random tunnel buffeting, Table 2 train, versus passive dampers.

The tail car's ride under the default random buffeting (St = 0.1, log-width
0.25, V_E = 0.8 U, C_E = 0.06, frozen field) at U = 102.3 m/s: Table 2's
dampers; the best passive dampers for the tail car's comfort within Table 2's
damping budget (`design_dampers(..., objective="comfort")`); a speed-scheduled
LQG controller with actuators on the tail car only and on every car; and an
H-infinity controller on the tail car. Each active design must keep the
closed loop stable from 0 to 400 m/s, where the passive train diverges at
373 m/s. The trade-off between the tail car's comfort and the actuator force
is mapped by changing the force weight.

The checks use routes other than the design's: a seeded 400 s realisation of
the field simulated through the closed loop (sample RMS against the spectral
RMS of `lti_response`), the passive comfort by `buffeting_response` (a banded
solver) against `lti_response` (a state-space one), and the closed loop's
eigenvalues from `control.interconnect` at every check speed.

A realisable design follows: LQG on the tail car with 10 Hz actuator lags,
a 1 ms delay and a 500 Hz discrete-time controller, its force weight raised
where the 5 kN RMS limit or the 15 kN saturation would be passed; its
stability proved between the check speeds (`trainss.active.certificate`),
its disk, gain, phase and delay margins at every schedule speed and between
(active-robustness.png), and the H-infinity designs' gamma checked against
the closed loop's norm at every schedule speed.

Part 2 has no active suspension: every row is context or verification.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import pathlib

import control
import numpy as np

from trainss import (
    BuffetingForce,
    Hardware,
    TrainParameters,
    buffeting_forces,
    buffeting_response,
    design_active,
    design_dampers,
    force_csd,
    lti_response,
    plant,
    preset,
)
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "active"
TITLE = "Active lateral suspension (LQG, H-infinity) against tunnel buffeting, Table 2 train"

TAIL = 5
FORCE_LIMIT = 5e3       # N RMS per actuator
TRADE_OFF_WEIGHTS = (50.0, 150.0, 400.0, 1e3, 2.5e3, 5e3, 2e4)   # force_limit as a weight, N
POINTS = ("front", "centre", "rear")
HAS_SLYCOT = importlib.util.find_spec("slycot") is not None   # the MIMO disk margins' mu bound
REALISABLE = Hardware(actuator_lag_hz=10.0, delay_s=1e-3, sample_hz=500.0)


def _simulated(design, seconds: float, seed: int):
    """Sample RMS of the tail car's a_Wd and the actuator forces, and their spectral RMS and 1-sigma."""
    loop = design.closed_loop(design.params.U, "comfort")
    names = [f"a_wd_{p}[{TAIL}]" for p in POINTS] + list(loop.output_labels[-2 * len(design.actuators):])
    spectral = lti_response(loop, design.params)
    dt, settle = 0.01, 20.0
    t = np.arange(0.0, seconds + settle, dt)
    out = control.forced_response(loop, t, buffeting_forces(design.params, BuffetingForce(), t, seed=seed).T)
    kept = t >= settle
    rows = {}
    for name in names:
        i = loop.output_labels.index(name)
        psd = spectral.psd[i]
        bandwidth = np.trapezoid(psd, spectral.f_hz) ** 2 / np.trapezoid(psd**2, spectral.f_hz)
        rows[name] = (float(np.sqrt(np.mean(out.outputs[i, kept] ** 2))), float(spectral.rms[i]),
                      0.5 / math.sqrt(bandwidth * seconds))
    return rows


def _cancelling_forces(params: TrainParameters, field: BuffetingForce) -> np.ndarray:
    """RMS (N) of the front and rear support forces that cancel the field's Fy, Mz on the tail car."""
    f = np.geomspace(*field.band_hz(params), 2001)
    csd = force_csd(params, field, f)[:, 2 * TAIL - 2:2 * TAIL, 2 * TAIL - 2:2 * TAIL]
    assert not isinstance(params.car_length, tuple)  # Table 2's cars are alike: one length
    arm = params.beta * params.car_length / 2
    # u_front + u_rear = -Fy, arm (u_rear - u_front) = -Mz
    mix = -0.5 * np.array([[1.0, -1.0 / arm], [1.0, 1.0 / arm]])
    spectra = np.real(np.einsum("ri,fij,rj->fr", mix, csd, mix))
    return np.sqrt(np.trapezoid(spectra, f, axis=0))


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    table2 = preset("sakuma2008-table2")
    field = BuffetingForce()
    speeds = np.arange(0.0, 401.0, 50.0 if fast else 20.0)
    options = functools.partial(design_active, speeds=speeds, check_step=10.0 if fast else 2.0,
                                force_limit=FORCE_LIMIT)
    # the ideal loops' rows need no margins: only the realisable design's robustness is reported
    ideal = functools.partial(options, robustness=False)
    tail = ideal(table2, actuators=[TAIL])
    every = ideal(table2)
    designs = {"LQG, tail car": tail, "LQG, every car": every,
               "H-inf, tail car": ideal(table2, actuators=[TAIL], method="hinf")}
    realisable = options(table2, actuators=[TAIL], hardware=REALISABLE, meet_limits=True)

    passive = buffeting_response(table2, field, [table2.U])
    comfort = design_dampers(table2, field,
                             objective="comfort", car=TAIL, speeds=[table2.U], sigma=0.1, starts=1)
    optimum = buffeting_response(comfort.params.replace(U=table2.U), field, [table2.U])
    baseline_tail = passive.a_wd_rms_mps2[0, TAIL - 1]
    optimum_tail = optimum.a_wd_rms_mps2[0, TAIL - 1]

    weights = TRADE_OFF_WEIGHTS[1::2] if fast else TRADE_OFF_WEIGHTS
    curve = [design_active(table2, speeds=[table2.U], actuators=[TAIL], force_limit=w, critical_scan_max=table2.U,
                           robustness=False, certify_range=False) for w in weights]
    curve_force = np.array([d.actuator_rms_n.max() for d in curve])
    curve_ratio = np.array([d.wd_ratio[TAIL - 1].max() for d in curve])
    # least force that halves the worst floor point: interpolated on the curve (force increasing)
    order = np.argsort(curve_force)
    halving_force = float(np.interp(0.5, curve_ratio[order][::-1], curve_force[order][::-1])) \
        if curve_ratio.min() <= 0.5 <= curve_ratio.max() else math.nan

    simulation = _simulated(tail, 200.0 if fast else 400.0, seed=7)
    cancel = _cancelling_forces(table2, field)

    fig, axes = new_figure(2, 2, figsize=(11.5, 8.5))
    (a, b), (c, d) = axes
    x = np.arange(3)
    bars = {"Table 2 dampers": baseline_tail, "passive comfort optimum": optimum_tail,
            **{name: design.active_wd_rms_mps2[TAIL - 1] for name, design in designs.items()}}
    for k, (name, values) in enumerate(bars.items()):
        a.bar(x + (k - 2) * 0.16, values, 0.16, label=name, color="k" if k == 0 else f"C{k - 1}")
    a.set_xticks(x, [f"{p} support" if p != "centre" else "centre" for p in POINTS])
    a.set_ylabel("tail car $a_{W_d}$ RMS [m/s$^2$]")
    a.set_title(f"tail car at U = {table2.U:g} m/s, default random buffeting")
    a.legend(fontsize="small")
    a.grid(True, axis="y", alpha=0.3)
    b.plot(1e-3 * curve_force, curve_ratio, "C1o-", label="LQG, tail car: force weight varied")
    b.axhline(0.5, color="0.4", ls="--", lw=0.8, label="half the passive value")
    b.axvline(1e-3 * FORCE_LIMIT, color="C3", ls=":", label=f"{FORCE_LIMIT / 1e3:g} kN RMS limit")
    b.axvline(1e-3 * cancel.max(), color="0.3", ls="-.", lw=0.8,
              label=f"force that cancels the tail car's load, {cancel.max() / 1e3:.2f} kN")
    if "H-inf, tail car" in designs:
        hinf = designs["H-inf, tail car"]
        b.plot([1e-3 * hinf.actuator_rms_n.max()], [hinf.wd_ratio[TAIL - 1].max()], "C3s", label="H-inf, tail car")
    b.set_xlabel("largest actuator RMS force [kN]")
    b.set_ylabel("tail car: worst floor point $a_{W_d}$, active / passive")
    b.set_yscale("log")
    b.set_title("comfort versus actuator force")
    b.legend(fontsize="small")
    b.grid(True, which="both", alpha=0.3)
    c.plot(tail.check_speeds_mps, tail.open_loop_abscissa, "k--", label="passive train (Table 2)")
    for k, (name, design) in enumerate(designs.items()):
        c.plot(design.check_speeds_mps, design.closed_loop_abscissa, f"C{k + 1}-", label=name)
    c.axhline(0.0, color="0.5", lw=0.8)
    c.axvline(tail.critical_speed_passive_mps, color="k", ls=":",
              label=f"passive divergence, {tail.critical_speed_passive_mps:.1f} m/s")
    c.set_xlabel("train speed U [m/s]")
    c.set_ylabel("max Re(s) [1/s]")
    c.set_title("closed-loop stability (eigenvalues of the interconnection)")
    c.legend(fontsize="small")
    c.grid(True, alpha=0.3)
    loop = tail.closed_loop(table2.U, "floor")
    response = lti_response(loop, table2)
    base = lti_response(plant(table2, "floor", output_cars=[TAIL]), table2)
    rear = f"a_rear[{TAIL}]"
    passive_psd = base.psd[base.outputs.index(rear)]
    d.loglog(base.f_hz, passive_psd, "k-", label="Table 2 dampers")
    d.loglog(response.f_hz, response.psd[response.outputs.index(rear)], "C1-", label="LQG, tail car")
    d.set_xlim(0.5, 20.0)
    d.set_ylim(1e-7 * passive_psd.max(), 3 * passive_psd.max())
    d.set_xlabel("frequency [Hz]")
    d.set_ylabel("PSD [(m/s$^2$)$^2$/Hz]")
    d.set_title("tail car floor acceleration at the rear support (unweighted)")
    d.legend(fontsize="small")
    d.grid(True, which="both", alpha=0.3)
    save(fig, out_dir / "active.png")
    figure = realisable.plot_robustness(U=table2.U).figure
    save(figure, out_dir / "active-robustness.png")

    sim_accel = simulation[f"a_wd_rear[{TAIL}]"]
    sim_force = simulation[f"u_rear[{TAIL}]"]
    lti_passive = lti_response(plant(table2, "comfort", output_cars=[TAIL]), table2).rms
    rows = [
        Check.context(FIGURE, "tail car a_Wd RMS, Table 2 dampers (front, centre, rear)",
                      ", ".join(f"{v:.4f}" for v in baseline_tail), "m/s^2",
                      note="default random buffeting at 102.3 m/s; the front and rear supports move with the yaw"),
        Check.context(FIGURE, "tail car a_Wd RMS, passive comfort optimum / Table 2 (worst point)",
                      float(optimum_tail.max() / baseline_tail.max()), "1",
                      note="support and coupler dampers (uniform) redistributed within Table 2's budget for the "
                           "tail car's comfort at 102.3 m/s"),
    ]
    for name, design in designs.items():
        rows += [
            Check.context(FIGURE, f"{name}: tail car a_Wd RMS active / passive (front, centre, rear)",
                          ", ".join(f"{v:.3f}" for v in design.wd_ratio[TAIL - 1]), "1",
                          note=f"force weight {FORCE_LIMIT:g} N; sensors and comfort weights on the actuated cars"),
            Check.context(FIGURE, f"{name}: largest actuator RMS force", float(design.actuator_rms_n.max()), "N",
                          note=f"limit {FORCE_LIMIT:g} N RMS per actuator"),
            Check.context(FIGURE, f"{name}: worst closed-loop max Re(s), 0-400 m/s",
                          float(design.closed_loop_abscissa.max()), "1/s",
                          note=f"at {design.check_speeds_mps[np.argmax(design.closed_loop_abscissa)]:g} m/s; "
                               f"{design.schedule_speeds_mps.size} schedule speeds"),
            Check.context(FIGURE, f"{name}: first critical speed with control",
                          design.critical_speed_active_mps, "m/s",
                          note=f"{design.critical_type_active}; the gains of 400 m/s held beyond it; passive: "
                               f"{design.critical_type_passive} at {design.critical_speed_passive_mps:.1f} m/s"),
            Check.verification(FIGURE, f"{name}: closed loop stable at every check speed 0-400 m/s",
                               float(design.closed_loop_abscissa.max()), passed=bool(np.all(design.closed_loop_stable)),
                               criterion="max Re(s) < 0 at every check speed",
                               note="eigenvalues of the loop at every check speed"),
            Check.verification(FIGURE, f"{name}: stability proved between the check speeds, 0-400 m/s",
                               f"{design.certificate.nodes} eigen-solves" if design.certificate else "not run",
                               passed=design.stable,
                               criterion="the scaled Gershgorin test holds on intervals covering 0-400 m/s",
                               note="trainss.active.certificate; the schedule is refined where it cannot pass "
                                    f"({design.schedule_speeds_mps.size} schedule speeds)"),
        ]
    hinf_info = designs["H-inf, tail car"].schedule.to_dict()["hinf"]
    worst_gap = max(i["achieved_norm"] / i["gamma"] for i in hinf_info)
    rows.append(Check.verification(FIGURE,
                                   "H-inf, tail car: the closed loop's norm within gamma at every schedule speed",
                                   worst_gap, passed=worst_gap <= 1 + 1e-3,
                                   criterion="||T_zw||_inf (Hamiltonian iteration) <= gamma (1 + 1e-3)",
                                   note=f"gamma bisected on the Riccati test of each speed; optimum "
                                        f"{hinf_info[0]['gamma_optimal']:.4g} to {hinf_info[-1]['gamma_optimal']:.4g}"))
    margins = realisable.robustness
    assert margins is not None  # robustness=True (the default) for the realisable design
    smallest = {f"{name} at the {at}": float(np.nanmin(margins.values(at, field)))
                for at in ("actuators", "sensors")
                for name, field in (("disk gain margin dB", "disk_gain_db"), ("delay margin s", "delay_margin_s"))}
    rows += [
        Check.context(FIGURE, "realisable LQG (10 Hz lag, 1 ms delay, 500 Hz): tail car a_Wd RMS active / passive",
                      ", ".join(f"{v:.3f}" for v in realisable.wd_ratio[TAIL - 1]), "1",
                      note="the hardware costs comfort against the ideal loop's; sensor noise included"),
        Check.verification(FIGURE, "realisable LQG: stable, proved between check speeds, positive margins, 0-400 m/s",
                           float(realisable.closed_loop_abscissa.max()),
                           passed=realisable.stable and margins.positive,
                           criterion="every eigenvalue of the sampled loop inside the unit circle, the certificate, "
                                     "every disk, gain, phase and delay margin > 0 at every schedule speed and between",
                           note="; ".join(f"smallest {k} {v:.3g}" for k, v in smallest.items())
                                + ("" if HAS_SLYCOT else "; disk margins need slycot's mu bound")),
        Check.verification(FIGURE, "realisable LQG: force RMS, peak and stroke within limits at every speed",
                           float(np.max(realisable.per_speed.force_rms_n)), unit="N",
                           passed=realisable.within_limits,
                           criterion="RMS <= 5 kN, Davenport's expected 600 s peak <= 15 kN at every speed 0-400 m/s",
                           note="force weight raised where needed (meet_limits); "
                                f"largest peak {np.max(realisable.per_speed.peak_force_n):.0f} N"),
    ]
    meets = bool(np.all(tail.wd_ratio[TAIL - 1] <= 0.5) and np.all(tail.actuator_rms_n < FORCE_LIMIT)
                 and tail.stable and tail.check_speeds_mps[0] == 0.0 and tail.check_speeds_mps[-1] >= 400.0)
    rows += [
        Check.verification(FIGURE, "LQG, tail car: halves the tail car's a_Wd RMS at every floor point, actuators "
                           "under 5 kN RMS, stable 0-400 m/s", float(tail.wd_ratio[TAIL - 1].max()), passed=meets,
                           criterion="active/passive <= 0.5 at front, centre and rear (true field, lti_response); "
                                     "every actuator RMS < 5000 N; closed-loop max Re(s) < 0 at every check speed",
                           note="the active suspension's design goal; the simulated record below checks the RMS values "
                                "in time"),
        Check.context(FIGURE, "least actuator RMS force that halves the tail car's worst floor point (LQG)",
                      halving_force, "N", note="interpolated on the trade-off curve of the force weight"),
        Check.context(FIGURE, "RMS support forces that cancel the field's Fy, Mz on the tail car (front, rear)",
                      ", ".join(f"{v:.0f}" for v in cancel), "N",
                      note="u_front + u_rear = -Fy, beta l* (u_rear - u_front) = -Mz under the field's CSD: "
                           "the LQG forces near it mean the controller all but cancels the load; halving the "
                           "acceleration of a mass-dominated body at ~3 Hz takes about half of it"),
        Check.verification(FIGURE, "simulated record vs spectral RMS: tail car rear a_Wd (LQG, tail car)",
                           sim_accel[0], sim_accel[1], "m/s^2", rtol=4 * sim_accel[2],
                           note="seeded realisation of the frozen field (buffeting_forces), control.forced_response "
                                "of the closed loop; tolerance 4 sigma of a sample RMS over the record"),
        Check.verification(FIGURE, "simulated record vs spectral RMS: tail car rear actuator force (LQG, tail car)",
                           sim_force[0], sim_force[1], "N", rtol=4 * sim_force[2],
                           note="the same record"),
        Check.verification(FIGURE, "passive tail car a_Wd RMS: lti_response vs buffeting_response (worst point)",
                           float(lti_passive.max()), float(baseline_tail.max()), "m/s^2", rtol=1e-3,
                           note="state-space frequency response against the banded solver of the buffeting module"),
    ]
    return rows


if __name__ == "__main__":
    script_main(run)
