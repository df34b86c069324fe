"""Ride comfort of a 16-car high-speed train on bogies at 300 km/h: tunnel buffeting and the track, per source.

The `hs-bogie` vehicle (docs/vehicles.md) as a 16-car train in Table 2's tunnel at
300 km/h, under two independent random sources: the buffeting field of Part 2
(`trainss.BuffetingForce`: V_E = 0.8 U, St = 0.1, log-width 0.25, C_E = 0.06,
frozen) and the track's lateral alignment on ORE B176's German low-disturbance
spectrum (`trainss.TrackIrregularity`, all wavelengths). `trainss.ride_response`
gives every car's W_d-weighted RMS floor acceleration and Sperling's Wz at the
floor points over the bogie pivots and at the centre, per source and combined.

The paper has no bogie vehicle: the rows are context (this model's numbers, with the
published range for high-speed trains in their notes) and verifications of the
identities the response rests on.
"""

from __future__ import annotations

import pathlib

import control
import numpy as np
import scipy.integrate

from trainss import (
    BuffetingForce,
    TrackIrregularity,
    buffeting_forces,
    buffeting_response,
    en12299_comfort_class,
    plant,
    preset,
    ride_response,
    weighting_gain,
)
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main
from trainss.model import assemble, coordinate_layout, track_input

FIGURE = "ride-hs-bogie"
TITLE = "Ride comfort of the 16-car hs-bogie train at 300 km/h: buffeting and the German low-disturbance track"

SPEED = 300 / 3.6              # m/s
PUBLISHED_WD = (0.1, 0.3)      # m/s^2: lateral W_d RMS of good high-speed service (EN 12299 Cc: very comfortable
#                                to comfortable; ISO 2631-1 Annex C: not uncomfortable below 0.315)
PUBLISHED_WZ = (1.5, 2.5)      # Sperling's Wz: GB/T 5599's "excellent" band


def _sources() -> dict:
    return {"buffeting": BuffetingForce(), "track": TrackIrregularity("german-low")}


def _direct_track_floor(params, track, f: np.ndarray, car: int, zeta: float) -> np.ndarray:
    """PSD of a floor accelerometer by the second-order solve (K - w^2 M + i w C) q = (B_K + i w B_C) u."""
    mats = assemble(params)
    B_K, B_C = track_input(params)
    layout = coordinate_layout(params)
    assert layout.phi is not None  # the hs-bogie train rolls
    row = np.zeros(layout.ndof)
    row[layout.y[car]], row[layout.alpha[car]] = 1.0, zeta
    row[layout.phi[car]] = params.floor_height - params.cg_height
    out = np.empty(f.size)
    for k, fk in enumerate(f):
        w = 2 * np.pi * fk
        y_t = np.exp(-1j * w * layout.wheelset_x / params.U)
        u = np.empty(2 * layout.n_wheelsets, dtype=complex)
        u[0::2], u[1::2] = y_t, -1j * w / params.U * y_t
        q = np.linalg.solve(mats.K - w * w * mats.M + 1j * w * mats.C, (B_K + 1j * w * B_C) @ u)
        out[k] = abs(-w * w * row @ q - params.gravity * q[layout.phi[car]]) ** 2
    return out * track.temporal_psd(params.U, f)


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    train = preset("hs-bogie", n_cars=16)
    r = ride_response(train, _sources(), [SPEED], keep_psd=True)     # Wz: the classic per-line method
    n = train.n_cars

    # the figure: W_d RMS and Wz per car and source, and the tail car's PSDs
    fig, axes = new_figure(1, 3, figsize=(15.5, 4.6))
    r.plot("cars", quantity="a_wd", ax=axes[0])
    axes[0].axhspan(*PUBLISHED_WD, color="0.85", zorder=0, label="published range, high-speed trains")
    axes[0].set_ylim(0.0, None)
    axes[0].legend(fontsize="x-small", loc="lower right")
    r.plot("cars", quantity="wz", ax=axes[1])
    axes[1].axhspan(*PUBLISHED_WZ, color="0.85", zorder=0, label="Sperling 1.5-2.5 (excellent)")
    axes[1].set_ylim(1.0, None)
    axes[1].legend(fontsize="x-small", loc="lower right")
    r.plot("psd", car=n, ax=axes[2])
    axes[2].set_xlim(0.05, 90.0)
    fig.suptitle("16 hs-bogie cars in Table 2's tunnel at 300 km/h: buffeting (C_E = 0.06) and the German "
                 "low-disturbance track; each car's worst floor point", fontsize="medium")
    save(fig, out_dir / f"{FIGURE}.png", dpi=110)

    checks = []
    combined = r.combined
    worst = combined.a_wd_rms_mps2[0].max(axis=1)
    for name in ("track", "buffeting", "combined"):
        stats = r.statistics(name)
        wd = stats.a_wd_rms_mps2[0].max(axis=1)
        wz = stats.wz[0].max(axis=1)
        top = int(np.argmax(wd)) + 1
        checks.append(Check.context(
            FIGURE, f"{name}: W_d RMS at each car's worst floor point, largest over the cars", float(wd[top - 1]),
            "m/s^2", note=f"head {wd[0]:.3f}, car 8 {wd[7]:.3f}, tail {wd[-1]:.3f} m/s^2; largest on car {top}, "
                          f"at the {r.positions[stats.worst_position()[0, top - 1]]} pivot; centres "
                          f"{stats.a_wd_rms_mps2[0, :, 1].min():.3f}-{stats.a_wd_rms_mps2[0, :, 1].max():.3f}"))
        checks.append(Check.context(
            FIGURE, f"{name}: Sperling's Wz, largest over the cars and floor points", float(wz.max()), "1",
            note=f"classic per-line Wz; head {wz[0]:.2f}, car 8 {wz[7]:.2f}, tail {wz[-1]:.2f}"))
        n_mv = stats.n_mv_lateral[0].max(axis=1)
        checks.append(Check.context(
            FIGURE, f"{name}: N_MV's lateral part 6 a_YP95, largest over the cars and floor points", float(n_mv.max()),
            "1", note=f"EN 12299's a_YP95 from the spectra; head {n_mv[0]:.2f}, car 8 {n_mv[7]:.2f}, tail "
                      f"{n_mv[-1]:.2f} ({en12299_comfort_class(float(n_mv.max()))})"))
    track_wd = r.statistics("track").a_wd_rms_mps2[0].max(axis=1)
    track_wz = r.statistics("track").wz[0].max(axis=1)
    inside = "inside" if PUBLISHED_WZ[0] <= track_wz.min() and track_wz.max() <= PUBLISHED_WZ[1] else "outside"
    f = r.psd_f_hz[0][np.isfinite(r.psd_f_hz[0])]
    weighted = r.statistics("track").psd_accel[0, -1, 2, :f.size] * weighting_gain(f) ** 2
    cumulative = scipy.integrate.cumulative_simpson(weighted, x=f, initial=0.0)
    above_2hz = 1 - float(np.interp(2.0, f, cumulative)) / float(cumulative[-1])
    checks.append(Check.context(
        FIGURE, "track alone against the published range 0.1-0.3 m/s^2 (W_d) and 1.5-2.5 (Wz)",
        f"W_d {track_wd.min():.3f}-{track_wd.max():.3f} m/s^2 inside; Wz {track_wz.min():.2f}-{track_wz.max():.2f} "
        f"{inside}",
        note="at the upper end of both: kinematic wheelsets on a stiff primary pass the short alignment waves "
             f"straight to the frames, and the secondary dampers carry them to the body ({100 * above_2hz:.0f} % of "
             "the tail car's rear-pivot W_d variance lies above 2 Hz); real wheelsets filter them through creep and "
             "contact geometry (docs/ride.md)"))
    checks.append(Check.context(
        FIGURE, "with buffeting: largest W_d RMS of any car (combined)", float(worst.max()), "m/s^2",
        note=f"buffeting alone {r.statistics('buffeting').a_wd_rms_mps2[0].max():.3f} m/s^2 dominates: Part 2's "
             "field (C_E = 0.06 in Table 2's tunnel, R*/a = 2.24) applied to this car is a modelling choice, not "
             "measured data; above the published 0.1-0.3 m/s^2"))

    # verifications: the identities the numbers rest on
    sums = max(float(np.max(np.abs(getattr(combined, q) ** 2 / sum(getattr(r.statistics(s), q) ** 2
                                                                       for s in r.sources) - 1)))
               for q in ("y_rms_m", "roll_rms_rad", "stroke_rms_m", "accel_rms_mps2", "a_wd_rms_mps2"))
    checks.append(Check.verification(
        FIGURE, "every combined mean square = the sum of the sources' (max rel. diff.)", sums, 0.0, "1", atol=1e-12,
        note="independent sources add in PSD, so in every mean square; Wz, a power of one, does not"))
    checks.append(Check.verification(
        FIGURE, "largest relative change of any RMS when every other grid point is dropped",
        float(r.grid_change.max()), 0.0, "1", atol=1e-3,
        note=f"{int(r.grid_points[0])} frequencies over {r.band_hz[0, 0]:.2g}-{r.band_hz[0, 1]:.3g} Hz, around every "
             "mode; on a grid four times as dense the RMS values move far less (tests/test_ride.py)"))

    one = preset("hs-bogie", n_cars=1)
    track = TrackIrregularity("german-low", wavelengths_m=(2.0, 300.0))
    f = np.geomspace(*track.band_hz(one), 400 if fast else 1500)
    via_plant = ride_response(one, track, f_hz=f, keep_psd=True, en12299=False).statistics("track").psd_accel[0, 0, 2]
    direct = _direct_track_floor(one, track, f, 0, float(coordinate_layout(one).rear_zeta[0]))
    checks.append(Check.verification(
        FIGURE, "one car: rear floor PSD under the track through the plant vs the direct frozen-field solve",
        float(np.max(np.abs(via_plant - direct)) / np.max(direct)), 0.0, "1", atol=1e-9,
        note="the plant's rate-free track inputs (y_t, psi_t per wheelset, delayed by x_w / U) against "
             "(K - w^2 M + i w C) q = (B_K + i w B_C) u"))

    paper = preset("sakuma2008-table2")
    banded = buffeting_response(paper, BuffetingForce(), keep_psd=True)
    assert banded.psd_f_hz is not None  # keep_psd=True
    grid = banded.psd_f_hz[0][np.isfinite(banded.psd_f_hz[0])]
    modal = ride_response(paper, BuffetingForce(), f_hz=grid, en12299=False)
    checks.append(Check.verification(
        FIGURE, "paper's car: buffeting alone through the plant vs buffeting_response (W_d RMS, max rel. diff.)",
        float(np.max(np.abs(modal.combined.a_wd_rms_mps2 / banded.a_wd_rms_mps2 - 1))), 0.0, "1", atol=1e-9,
        note="modal form of the plant against the banded second-order solves, on buffeting_response's grid"))

    record = 120.0 if fast else 300.0
    spectral = ride_response(one, {"buffeting": BuffetingForce(),
                                   "track": TrackIrregularity("german-low", wavelengths_m=(4.0, 250.0))},
                             keep_psd=True, en12299=False)
    timepts = np.arange(0.0, 20.0 + record, 0.002)
    sys = plant(one, "comfort", inputs=("forces", "track"))
    inputs = np.hstack([buffeting_forces(one, BuffetingForce(), timepts, seed=21),
                        TrackIrregularity("german-low", wavelengths_m=(4.0, 250.0)).realisation(
                            one, timepts, seed=22).inputs])
    weighted = control.forced_response(sys, timepts, inputs.T).outputs[:, timepts >= 20.0]
    fs = spectral.psd_f_hz[0][np.isfinite(spectral.psd_f_hz[0])]
    psd = spectral.combined.psd_accel[0, 0] * weighting_gain(fs) ** 2
    spread = np.sqrt(scipy.integrate.simpson(psd**2, x=fs, axis=-1) / record) / scipy.integrate.simpson(psd, x=fs,
                                                                                                      axis=-1)
    z = (np.mean(weighted**2, axis=1) / spectral.combined.a_wd_rms_mps2[0, 0] ** 2 - 1) / spread
    worst_z = float(np.abs(z).max())
    checks.append(Check.verification(
        FIGURE, "one car simulated under both sources: largest |z| of the W_d mean squares",
        worst_z, passed=worst_z < 4, criterion="|z| < 4, z = (sample / spectral - 1) / sqrt(int G^2 / T) * int G",
        note=f"{record:g} s of a seeded buffeting realisation and a seeded track realisation together through the "
             "plant's W_d outputs (control.forced_response), against the combined spectral mean squares"))
    return checks


if __name__ == "__main__":
    script_main(run)
