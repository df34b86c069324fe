"""Ride comfort under random tunnel buffeting versus train speed: Table 2's train, 5, 8 and 16 cars.

Part 2's travelling sinusoid becomes a random field with the same properties
(`trainss.BuffetingForce`: V_E = 0.8 U, a log-normal band around St = 0.1 with
log-width 0.25, variance F_E^2 / 2, C_E = 0.06, frozen). For Table 2's cars and
dampers, 5 and 16 of them, the ISO 2631-1 / EN 12299 W_d-weighted RMS floor
acceleration of the head, middle and tail cars is computed versus train speed
at the front support, centre and rear support, with EN 12299's lateral part of
N_MV (6 a_YP95, from the spectra) and Sperling's Wz (classic); the PSDs at the
paper's 102.3 m/s show where the weighted energy sits and which modes carry it.
An 8-car train at 300-400 km/h, with and without a random wake load on its
tail car (docs/excitation.md), is set beside the published 8-car tail-car
result (Li et al., Vibration 6, 2023: 0.53 m/s^2, Sperling 2.26 at 400 km/h).
Checks: the narrow-band limit against the paper's sinusoid, the frequency
grid's convergence, a simulated 5-minute record against the spectral RMS and
against the spectral a_YP95.

Part 2 gives no comfort numbers: every result row is context (this model's
numbers); the checks are verifications.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import scipy.integrate

from trainss import (
    BuffetingForce,
    TravellingForce,
    buffeting_response,
    en12299_comfort_class,
    preset,
    simulate_buffeting,
    sperling_comfort_class,
    steady_state,
    weighting_gain,
)
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "comfort-speed"
TITLE = "Random buffeting: W_d-weighted comfort of head, middle and tail cars versus speed (Table 2)"

PAPER_SPEED = 102.3     # m/s, Table 2
RECORD_S = 300.0        # EN 12299's 5-minute record
TRAINS = (5, 16)
TAIL_CARS = 8           # the published train's length
TAIL_SPEEDS = (83.33, 97.22, 111.11)     # 300, 350, 400 km/h
WAKE_C_W = 0.05         # RMS lateral force coefficient of the tail's wake on rho U^2 pi a^2 / 2: ours
                        # (no source gives one)
PUBLISHED_TAIL = {"accel_mps2": 0.53, "wz": 2.26}   # Li, Li, Wei & Zhang, Vibration 6 (2023) 1048, 8 cars at 400 km/h


def _cars(n: int) -> dict[str, int]:
    return {"head": 1, "middle": (n + 1) // 2, "tail": n}


def _spectral_std(f: np.ndarray, psd: np.ndarray, record_s: float) -> np.ndarray:
    """Relative standard deviation of a sample mean square over one period: sqrt(int G^2 / T) / int G."""
    mean_square = scipy.integrate.simpson(psd, x=f, axis=-1)
    return np.sqrt(scipy.integrate.simpson(psd**2, x=f, axis=-1) / record_s) / mean_square


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    force = BuffetingForce()
    speeds = np.arange(40.0, 141.0, 10.0 if fast else 5.0)
    shown = [60.0, 100.0, 140.0]
    results = {n: buffeting_response(preset("sakuma2008-table2", n_cars=n), force, speeds, keep_psd=False)
               for n in TRAINS}

    # (1) weighted RMS versus speed, head / middle / tail, worst floor point and centre; N_MV's lateral part
    fig, axes = new_figure(2, 2, figsize=(11.5, 8.2), sharex=True)
    for col, n in enumerate(TRAINS):
        r = results[n]
        ax = axes[0, col]
        centre = r.positions.index("centre")
        for k, ((label, car), colour) in enumerate(zip(_cars(n).items(), ("C0", "C1", "C3"))):
            worst = r.a_wd_rms_mps2[:, car - 1].max(axis=1)
            width = 3.0 - 1.0 * k                         # later lines thinner: coinciding lines stay visible
            ax.plot(speeds, worst, "-", color=colour, lw=width, marker=".",
                    label=f"{label} (car {car}), worst floor point")
            ax.plot(speeds, r.a_wd_rms_mps2[:, car - 1, centre], "--", color=colour, lw=width,
                    label=f"{label} (car {car}), centre")
        ax.axvline(PAPER_SPEED, color="0.5", lw=0.8, ls=":", label="102.3 m/s (Table 2)")
        ax.set_title(f"{n} cars, Table 2 dampers")
        ax.set_ylabel("$W_d$-weighted RMS floor acceleration [m/s$^2$]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper left", title="the centres of all cars nearly coincide",
                  title_fontsize=7.5)
        top = ax.secondary_xaxis("top", functions=(lambda u: 3.6 * u, lambda v: v / 3.6))
        top.set_xlabel("train speed [km/h]")
        r.plot("speeds", ax=axes[1, col], quantity="n_mv", cars=list(_cars(n).values()))
        axes[1, col].set_title(f"{n} cars: EN 12299's lateral part of N_MV, with its comfort classes",
                               fontsize="medium")
    fig.suptitle("random buffeting (V_E = 0.8 U, St = 0.1, s = 0.25, C_E = 0.06, frozen field)", fontsize="medium")
    save(fig, out_dir / f"{FIGURE}.png", dpi=120)

    # (2) PSDs at the paper's speed, 16 cars, with the modes
    long = buffeting_response(preset("sakuma2008-table2", n_cars=16), force, [PAPER_SPEED], keep_psd=True)
    fig, ax = new_figure(figsize=(7.4, 4.6))
    long.plot("psd", ax=ax, cars=list(_cars(16).values()))
    ax.set_xlim(0.4, 15.0)
    ax.set_title("16 cars at U = 102.3 m/s: floor acceleration PSD at each car's worst floor point")
    save(fig, out_dir / f"{FIGURE}-psd.png", dpi=120)

    # (3) an 8-car train at 300-400 km/h, the field alone and with a wake load on its tail car
    eight = preset("sakuma2008-table2", n_cars=TAIL_CARS)
    wake = BuffetingForce(wake_C_W=WAKE_C_W)
    plain, waked = (buffeting_response(eight, f, TAIL_SPEEDS, keep_psd=False) for f in (force, wake))
    fig, (ax_a, ax_w) = new_figure(1, 2, figsize=(11.5, 4.6))
    cars = np.arange(1, TAIL_CARS + 1)
    for i, (U, colour) in enumerate(zip(TAIL_SPEEDS, ("C0", "C1", "C3"))):
        kmh = f"{3.6 * U:.0f} km/h"
        ax_a.plot(cars, waked.a_wd_rms_mps2[i].max(axis=1), "-o", color=colour, lw=2.5, label=f"{kmh}, field + wake")
        ax_a.plot(cars, plain.a_wd_rms_mps2[i].max(axis=1), "--", color=colour, lw=1.2, label=f"{kmh}, field alone")
        ax_w.plot(cars, waked.wz[i].max(axis=1), "-o", color=colour, lw=2.5, label=f"{kmh}, field + wake")
        ax_w.plot(cars, plain.wz[i].max(axis=1), "--", color=colour, lw=1.2, label=f"{kmh}, field alone")
    ax_a.plot([TAIL_CARS], [PUBLISHED_TAIL["accel_mps2"]], "k*", ms=12,
              label="Li et al. 2023, tail car, 400 km/h (not W_d-weighted)")
    ax_w.plot([TAIL_CARS], [PUBLISHED_TAIL["wz"]], "k*", ms=12, label="Li et al. 2023, tail car, 400 km/h")
    ax_a.set_ylabel("$W_d$-weighted RMS floor acceleration, worst floor point [m/s$^2$]")
    ax_w.set_ylabel("Sperling $W_z$ (classic, 0.2 Hz lines), worst floor point")
    for ax in (ax_a, ax_w):
        ax.set_xlabel("car (1 = head)")
        ax.set_xticks(cars)
        ax.grid(True, alpha=0.3)
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + 0.45 * (high - low))          # room for the legend above the lines
        ax.legend(fontsize=7.5, ncol=2, loc="upper left")
    low, high = ax_w.get_ylim()
    for start, stop, words in ((1.0, 2.0, "just noticeable"), (2.0, 2.5, "clearly noticeable"),
                               (2.5, 3.0, "more pronounced"), (3.0, 3.25, "strong, irregular")):
        if stop > low and start < high:
            ax_w.axhspan(start, stop, color="0.8" if start in (1.0, 2.5) else "0.65", alpha=0.15, lw=0, zorder=0)
            ax_w.text(1.05, (max(start, low) + min(stop, high)) / 2, words, fontsize="x-small", color="0.3",
                      va="center")
    ax_w.set_ylim(low, high)
    fig.suptitle(f"{TAIL_CARS} cars (Table 2 cars and dampers): the field alone, and with a wake load on the tail car "
                 f"(C_W = {WAKE_C_W:g}, St_W = 0.2 on H = 2a, at its rear end)", fontsize="medium")
    save(fig, out_dir / f"{FIGURE}-tail.png", dpi=120)

    checks = []
    for n in TRAINS:
        r = results[n]
        picked = _cars(n)
        for speed in shown:
            i = int(np.argmin(np.abs(speeds - speed)))
            worst = r.a_wd_rms_mps2[i].max(axis=1)
            ratio = worst[picked["tail"] - 1] / worst[picked["head"] - 1]
            checks.append(Check.context(
                FIGURE, f"{n} cars, U = {speeds[i]:g} m/s: tail / head a_Wd RMS (worst floor point)", float(ratio),
                "1", note=f"head {worst[0]:.3f}, middle {worst[picked['middle'] - 1]:.3f}, tail {worst[-1]:.3f} m/s^2; "
                          f"Wz up to {r.wz[i].max():.2f}"))
        worst_car = int(np.argmax(r.a_wd_rms_mps2.max(axis=(0, 2)))) + 1
        checks.append(Check.context(
            FIGURE, f"{n} cars: largest a_Wd RMS over 40-140 m/s", float(np.nanmax(r.a_wd_rms_mps2)), "m/s^2",
            note=f"car {worst_car}, at {speeds[np.argmax(r.a_wd_rms_mps2.max(axis=(1, 2)))]:g} m/s; the front and "
                 "rear supports see the yaw too (a_Wd there is about three times the centre's); ISO 2631-1's "
                 "comfort scale calls 0.315-0.63 m/s^2 'a little uncomfortable'"))

    # narrow band: the paper's sinusoid
    table2 = preset("sakuma2008-table2")
    narrow = BuffetingForce(log_width=1e-4)
    limit = buffeting_response(table2, narrow)
    sinusoid = steady_state(table2, TravellingForce(speed=narrow.convection_speed(table2),
                                                    frequency=narrow.centre_frequency(table2)))
    narrow_diff = float(np.max(np.abs(limit.y_rms_m[0] / (sinusoid.y_amplitude[0] / math.sqrt(2)) - 1)))
    checks.append(Check.verification(
        FIGURE, "narrow band (s = 1e-4) y RMS vs the sinusoid's amplitude / sqrt 2, every car (max rel. diff.)",
        narrow_diff, 0.0, "1", atol=1e-5, note="the log-normal band tends to the paper's travelling force as s -> 0; "
                                                "the difference falls as s^2"))
    change = max(float(np.nanmax(r.grid_change)) for r in results.values())
    checks.append(Check.verification(
        FIGURE, "largest relative change of any RMS when every other grid point is dropped", change, 0.0, "1",
        atol=1e-2, note=f"modal grid ({int(max(r.grid_points.max() for r in results.values()))} frequencies at most "
                        "per speed); the full grid's own error is smaller (Simpson's rule)"))

    # a simulated record against the spectral RMS
    spectral = buffeting_response(table2, force, keep_psd=True)
    assert spectral.psd_f_hz is not None and spectral.psd_accel is not None  # keep_psd=True
    assert spectral.a_yp95_mps2 is not None  # en12299=True (the default)
    sim = simulate_buffeting(table2, force, np.arange(0.0, RECORD_S, 0.01), seed=2008)
    fs = spectral.psd_f_hz[0]
    weighted = spectral.psd_accel[0] * weighting_gain(fs) ** 2
    z = (sim.a_wd_rms() ** 2 / spectral.a_wd_rms_mps2[0] ** 2 - 1) / _spectral_std(fs, weighted, RECORD_S)
    worst_z = float(np.abs(z).max())
    checks.append(Check.verification(
        FIGURE, "simulated 300 s record: largest |z| of the sample a_Wd mean squares (every car and floor point)",
        worst_z, passed=worst_z < 4, criterion="|z| < 4, z = (sample / spectral - 1) / (1 / sqrt(B_eff T))",
        note="seeded spectral-representation record through the banded Newmark integrator; the standard deviation "
             "of a sample mean square is 1 / sqrt(bandwidth x record length)"))
    en = sim.en12299()
    tail = en.a_p95_mps2[-1]
    checks.append(Check.context(
        FIGURE, "EN 12299 lateral a_YP95 of the tail car at 102.3 m/s (simulated 300 s)", float(tail.max()), "m/s^2",
        note=f"front {tail[0]:.3f}, centre {tail[1]:.3f}, rear {tail[2]:.3f} m/s^2: 95th percentile of 60 windows "
             f"of 5 s; its lateral share of N_MV (6 a_YP95) is {6 * tail.max():.2f} at the worst point"))
    spectral_tail = spectral.a_yp95_mps2[0, -1]
    checks.append(Check.context(
        FIGURE, "EN 12299 lateral a_YP95 of the tail car at 102.3 m/s (from the spectrum)", float(spectral_tail.max()),
        "m/s^2", note=f"front {spectral_tail[0]:.3f}, centre {spectral_tail[1]:.3f}, "
                      f"rear {spectral_tail[2]:.3f} m/s^2: "
                      "the 95th percentile of the 5 s RMS distribution of the Gaussian response; N_MV's lateral part "
                      f"{6 * spectral_tail.max():.2f} ('{en12299_comfort_class(6 * spectral_tail.max())}')"))
    windows = en.window_rms_mps2
    below = (windows < spectral.a_yp95_mps2[0][..., None]).sum(axis=-1)
    count = windows.shape[-1]
    worst_gap = float(np.max(np.abs(below - 0.95 * count)) / math.sqrt(count * 0.95 * 0.05))
    checks.append(Check.verification(
        FIGURE, "simulated 300 s record: windows below the spectral a_YP95, largest |z| (every car and floor point)",
        worst_gap, passed=worst_gap < 4, criterion="|z| < 4, z = (count - 0.95 n) / sqrt(0.95 0.05 n), n = 60 windows",
        note="distribution-free: below the true 95th percentile lie binomial(n, 0.95) of the windows"))

    # the 8-car train with a wake load on its tail car, beside the published tail car
    for i, U in enumerate(TAIL_SPEEDS):
        worst_w, worst_p = waked.a_wd_rms_mps2[i].max(axis=1), plain.a_wd_rms_mps2[i].max(axis=1)
        checks.append(Check.context(
            FIGURE,
            f"{TAIL_CARS} cars + wake C_W = {WAKE_C_W:g}, {3.6 * U:.0f} km/h: tail / head a_Wd RMS (worst point)",
            float(worst_w[-1] / worst_w[0]), "1",
            note=f"tail {worst_w[-1]:.3f} m/s^2 (field alone {worst_p[-1]:.3f}), car {TAIL_CARS - 1} {worst_w[-2]:.3f} "
                 f"({worst_p[-2]:.3f}), head {worst_w[0]:.3f} ({worst_p[0]:.3f}); tail Wz {waked.wz[i, -1].max():.2f} "
                 f"({plain.wz[i, -1].max():.2f}); the wake at f_W = {wake.wake_frequency(eight.replace(U=U)):.1f} Hz"))
    last = len(TAIL_SPEEDS) - 1
    checks.append(Check.context(
        FIGURE, f"{TAIL_CARS} cars + wake, 400 km/h: tail car Wz (published 8-car result 2.26)",
        float(waked.wz[last, -1].max()), "1",
        note=f"Li et al. 2023 (Vibration 6, 1048): tail car Sperling 2.26 and 0.53 m/s^2 (kind not stated) under CFD "
             f"loads; trainss: Wz {waked.wz[last, -1].max():.2f} "
             f"('{sperling_comfort_class(waked.wz[last, -1].max())}'), a_Wd {waked.a_wd_rms_mps2[last, -1].max():.3f} "
             f"m/s^2, the tunnel field alone Wz {plain.wz[last, -1].max():.2f}: Part 2's field (C_E = 0.06) already "
             "loads every car, and a wake shed at St 0.2 on 2a (6.3 Hz) lies above the body modes (0.6-1.3 Hz)"))
    return checks


if __name__ == "__main__":
    script_main(run)
