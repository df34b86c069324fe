"""Active secondary suspension on the tail car of the 16-car hs-bogie train: LQG and skyhook.

The 16-car `hs-bogie` train in Table 2's tunnel at 300 km/h (83.3 m/s), under
the buffeting field (St = 0.1, V_E = 0.8 U, C_E = 0.06, frozen) and the
German low-disturbance track together: the tail car's secondary lateral
actuators (between body and bogie frame, the reaction on the frame) driven by
an LQG (`trainss.active.design_active_bogie`, scheduled on 10..400 m/s) and by
skyhook (the body's absolute velocity at each actuator, a 20 Hz roll-off, the
gain tuned for the least worst-point W_d RMS within 5 kN RMS). Every number
is taken on the whole train under the true sources (every wheelset's delay)
with the sensor noise, and the loop's stability over 0..400 m/s on a 2 m/s
grid with a proof between (`trainss.active.certificate`).

The trade-off is mapped by sweeping the LQG's acceleration scale and the
skyhook gain: worst-point W_d RMS and stroke against the RMS force.

No paper has this vehicle: the rows are context and verifications.
"""

from __future__ import annotations

import pathlib

import numpy as np

from trainss import BuffetingForce, TrackIrregularity, preset, ride_response
from trainss.active import BogieActiveDesign, design_active_bogie
from trainss.errors import InputError
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "bogie-active-tradeoff"
TITLE = "Active secondary suspension on the tail car of the 16-car hs-bogie train at 300 km/h"

N_CARS = 16
FORCE_LIMIT = 5e3                     # N RMS per actuator
TARGET = 0.30                         # the least reduction of the worst-point W_d RMS the issue asks for
LQG_SCALES = (1.0, 0.5, 0.3, 0.2, 0.15, 0.1, 0.08, 0.065, 0.05)     # acceleration_scale, m/s^2
SKYHOOK_GAINS = (1e4, 3e4, 1e5, 2e5, 4e5, 7e5, 1e6, 1.5e6, 2.2e6, 3e6)    # N s/m


def _sweep(train, method: str, values) -> list[tuple[float, BogieActiveDesign | None]]:
    """Designs at the check speed alone (no stability range) for each weight; a loop unstable at U stops."""
    found: list[tuple[float, BogieActiveDesign | None]] = []
    for value in values:
        try:
            if method == "lqg":
                d = design_active_bogie(train, "lqg", acceleration_scale=value, schedule_speeds=[train.U],
                                        stability_range=None)
            else:
                d = design_active_bogie(train, "skyhook", gain=value, stability_range=None)
        except InputError:          # the loop is unstable on the whole train at U: no stationary response
            found.append((value, None))
            continue
        found.append((value, d))
    return found


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    train = preset("hs-bogie", n_cars=N_CARS)
    if fast:
        lqg = design_active_bogie(train, "lqg", schedule_speeds=[train.U], stability_range=None)
        skyhook = design_active_bogie(train, "skyhook", gain=1.6e6, stability_range=None)
        lqg_sweep = _sweep(train, "lqg", LQG_SCALES[::3])
        sky_sweep = _sweep(train, "skyhook", SKYHOOK_GAINS[::3])
    else:
        lqg = design_active_bogie(train, "lqg")
        skyhook = design_active_bogie(train, "skyhook")
        lqg_sweep = _sweep(train, "lqg", LQG_SCALES)
        sky_sweep = _sweep(train, "skyhook", SKYHOOK_GAINS)

    # the figure: comfort and stroke against the force, both designs' sweeps and the chosen designs
    fig, axes = new_figure(1, 2, figsize=(12.0, 4.6))
    passive = lqg.passive_wd_rms_mps2
    for sweep, label, style in ((lqg_sweep, "LQG, acceleration scale swept", "o-"),
                                (sky_sweep, "skyhook, gain swept", "s-")):
        kept = [d for _, d in sweep if d is not None]
        force = np.array([d.force_rms_n.max() for d in kept]) / 1e3
        axes[0].plot(force, [d.wd_rms_mps2 for d in kept], style, label=label)
        axes[1].plot(force, [d.stroke_rms_m.max() * 1e3 for d in kept], style, label=label)
    for d, label, marker in ((lqg, "LQG design", "*"), (skyhook, "skyhook design (tuned)", "P")):
        axes[0].plot(d.force_rms_n.max() / 1e3, d.wd_rms_mps2, marker, ms=14, color="k", label=label)
        axes[1].plot(d.force_rms_n.max() / 1e3, d.stroke_rms_m.max() * 1e3, marker, ms=14, color="k", label=label)
    axes[0].axhline(passive, color="0.3", ls="--", label=f"passive ({passive:.3f} m/s$^2$)")
    axes[0].axhline((1 - TARGET) * passive, color="tab:red", ls=":", label="30 % below passive")
    axes[1].axhline(lqg.passive_stroke_rms_m.max() * 1e3, color="0.3", ls="--", label="passive")
    for ax in axes:
        ax.axvline(FORCE_LIMIT / 1e3, color="tab:red", ls="-.", label="5 kN RMS limit")
        ax.set_xlabel("largest RMS actuator force (kN)")
        ax.set_xlim(0.0, None)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("tail car, worst floor point: W$_d$ RMS (m/s$^2$)")
    axes[0].set_ylim(0.0, None)
    axes[1].set_ylabel("largest RMS secondary stroke (mm)")
    axes[1].set_ylim(0.0, None)
    axes[0].legend(fontsize="x-small", loc="center right")
    axes[1].legend(fontsize="x-small", loc="lower right")
    axes[1].set_title(f"bump stops at ±{lqg.clearance_m * 1e3:.0f} mm: 3 sigma ≤ {lqg.clearance_m * 1e3 / 3:.1f} mm",
                      fontsize="small")
    fig.suptitle("16 hs-bogie cars at 300 km/h, buffeting + German low-disturbance track, sensor noise included: "
                 "the tail car's actuators", fontsize="medium")
    save(fig, out_dir / f"{FIGURE}.png", dpi=110)

    checks = [Check.context(FIGURE, "passive tail car: worst floor point W_d RMS (buffeting + track)", passive,
                            "m/s^2", note=f"at the {lqg.worst_point} pivot; buffeting alone "
                                          f"{lqg.passive_wd_rms_by_source_mps2['buffeting']:.3f}, track alone "
                                          f"{lqg.passive_wd_rms_by_source_mps2['track']:.3f} m/s^2")]
    for d in (lqg, skyhook):
        name = d.method.upper() if d.method == "lqg" else "skyhook"
        parts = d.wd_rms_by_source_mps2
        gain = f"; c = {d.gain:.3g} N s/m, 20 Hz roll-off" if d.gain is not None else ""
        checks.append(Check.context(
            FIGURE, f"{name}: tail car worst floor point W_d RMS", d.wd_rms_mps2, "m/s^2",
            note=f"{d.worst_point} pivot; buffeting {parts['buffeting']:.4f}, track {parts['track']:.4f}, sensor "
                 f"noise {parts['noise']:.4f} m/s^2{gain}"))
        checks.append(Check.verification(
            FIGURE, f"{name}: reduction of the worst-point W_d RMS against passive", d.reduction,
            passed=d.reduction >= TARGET, criterion=">= 0.30", unit="1"))
        checks.append(Check.verification(
            FIGURE, f"{name}: largest RMS actuator force", float(d.force_rms_n.max()), passed=bool(
                d.force_rms_n.max() <= FORCE_LIMIT), criterion="<= 5000 N", unit="N"))
        checks.append(Check.verification(
            FIGURE, f"{name}: largest RMS secondary stroke", float(d.stroke_rms_m.max()),
            passed=bool(3 * d.stroke_rms_m.max() <= d.clearance_m), unit="m",
            criterion=f"3 sigma <= bump-stop clearance {d.clearance_m:g} m",
            note=f"passive {d.passive_stroke_rms_m.max() * 1e3:.2f} mm"))
        if d.stability is not None:
            s = d.stability
            cert = s.certificate
            checks.append(Check.context(
                FIGURE, f"{name}: first speed where the closed loop loses stability (0..400 m/s)",
                s.critical_speed_mps, "m/s",
                note=f"passive train {d.passive_critical_speed_mps:.2f} m/s (the head car's yaw divergence, which "
                     "the tail car's actuators do not reach); stable on the 2 m/s grid below it and proved stable "
                     f"from {cert.range_mps[0]:g} to {cert.range_mps[1]:g} m/s ({cert.nodes} eigen-solves)"))
            checks.append(Check.verification(
                FIGURE, f"{name}: stability proved from 0 m/s up to the last grid speed below the crossing",
                "certified" if cert.certified else f"failed on {cert.failed_mps}", passed=cert.certified,
                criterion="Gershgorin certificate, trainss.active.certificate"))

    # zero controller: the loop is the passive train, as ride_response gives it
    ride = ride_response(train, {"buffeting": BuffetingForce(), "track": TrackIrregularity("german-low")},
                         en12299=False)
    reference = float(ride.combined.a_wd_rms_mps2[0, -1].max())
    checks.append(Check.verification(
        FIGURE, "passive tail car through the loop's machinery vs ride_response (rel. diff.)",
        abs(passive / reference - 1), 0.0, "1", atol=1e-6,
        note="the loop with a zero controller (no states: the same modal grid) through trainss.ride.system_psds "
             "against ride_response's combined W_d RMS of the tail car's worst point"))
    best_lqg = min((d.wd_rms_mps2 for _, d in lqg_sweep if d is not None and d.force_rms_n.max() <= FORCE_LIMIT),
                   default=float("nan"))
    unstable = [value for value, d in lqg_sweep if d is None]
    checks.append(Check.context(
        FIGURE, "LQG sweep: least worst-point W_d RMS within 5 kN", best_lqg, "m/s^2",
        note=("the whole train is unstable at 300 km/h with acceleration_scale "
              f"{', '.join(f'{v:g}' for v in unstable)} m/s^2, the one-car train is not: the design model (the "
              "car alone, without its neighbours) stops being good enough" if unstable
              else "every weight of the sweep is stable")))
    return checks


if __name__ == "__main__":
    script_main(run)
