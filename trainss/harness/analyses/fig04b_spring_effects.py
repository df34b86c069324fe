"""Part 2 Fig. 4(b): effect of k_theta, k_b and k_eta on the bands and velocities, vacuum, beta = 0.72."""

from __future__ import annotations

import functools
import math
import pathlib

import numpy as np

from trainss import bands, dispersion, preset, transmission, wavenumbers
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "fig04b"
TITLE = "Effect of the inter-car and support springs on wave propagation, vacuum, beta = 0.72"

ALL_SPRINGS = preset("sakuma2008-table1-vacuum", k_theta=3.0e7)
CASES = {
    "all springs": ALL_SPRINGS,
    "k_eta = 0": ALL_SPRINGS.replace(k_eta=0.0),
    "k_theta = 0": ALL_SPRINGS.replace(k_theta=0.0),
    "k_b = 0": ALL_SPRINGS.replace(k_f=0.0, k_b=0.0),
}
ZERO_HZ = 1e-9  # a width or frequency this small is zero (round-off)


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    k = np.linspace(1e-3, math.pi, 2000)
    fig, axes = new_figure(len(CASES), 1, sharex=True, figsize=(7, 10))
    found = {}
    for ax, (name, params) in zip(axes, CASES.items()):
        disp = dispersion(params, k)
        found[name] = bands(params).bands
        for branch, label in ((0, "Mode 1"), (2, "Mode 2")):
            f = disp.f_hz[:, branch]
            ax.plot(f, disp.phase_velocity[:, branch], color=f"C{branch // 2}", label=f"{label} c_ph")
            ax.plot(f, np.abs(disp.group_velocity[:, branch]), "--", color=f"C{branch // 2}",
                    label=f"{label} |c_gp|")
        ax.set_yscale("log")
        ax.set_ylim(0.1, 1e4)
        ax.set_ylabel("velocity [m/s]")
        ax.set_title(name, fontsize="medium")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize="x-small", ncol=2)
    axes[-1].set_xlabel("f [Hz]")
    fig.suptitle("Fig. 4(b): vacuum, beta = 0.72")
    save(fig, out_dir / "fig04b.png")

    base, no_eta, no_theta, no_b = (found[n] for n in CASES)
    width = {name: [band.width_hz for band in b] for name, b in found.items()}
    others = lambda name, mode: [w[mode] for n, w in width.items() if n != name]  # noqa: E731
    narrowest_other = min(others("k_theta = 0", 1))
    wider = [width["k_b = 0"][m] / max(others("k_b = 0", m)) for m in (0, 1)]
    mode2_above = all(b[1].width_hz > b[0].width_hz and b[1].f_min_hz > b[0].f_max_hz for b in found.values())
    edge = functools.partial(Check.quantitative,
                             note="the paper's two-decimal reading of its figure; the edges are closed forms here",
                             see="band-edges-read-off-the-figures")
    return [
        edge(FIGURE, "all springs: Mode 1 lower edge", "0.69", base[0].f_min_hz, "Hz"),
        edge(FIGURE, "all springs: Mode 1 upper edge", "0.71", base[0].f_max_hz, "Hz"),
        edge(FIGURE, "all springs: Mode 2 lower edge", "0.91", base[1].f_min_hz, "Hz"),
        edge(FIGURE, "all springs: Mode 2 upper edge", "1.52", base[1].f_max_hz, "Hz"),
        Check.qualitative(FIGURE, "all cases: Mode 2's band wider than and above Mode 1's",
                          "the frequency band of Mode 2 is wider than that of Mode 1, and higher; this is also "
                          "the case for the other results shown in Fig. 4(b)",
                          min(b[1].width_hz - b[0].width_hz for b in found.values()), mode2_above, "Hz",
                          criterion="in all four cases: Mode 2 wider, and its lower edge above Mode 1's upper",
                          note="smallest width difference over the four cases"),
        Check.qualitative(FIGURE, "k_eta = 0: Mode 1 band width",
                          "no propagation band exists for the translational mode (Mode 1)", no_eta[0].width_hz,
                          no_eta[0].width_hz < ZERO_HZ, "Hz", criterion=f"width < {ZERO_HZ:g} Hz (round-off)",
                          note="without k_eta the cars' translations are uncoupled"),
        Check.qualitative(FIGURE, "k_theta = 0: Mode 2 width / narrowest of the other cases",
                          "the range of Mode 2 is significantly narrower than for the other cases; even without "
                          "rotational springs, a narrow propagation band of Mode 2 exists",
                          no_theta[1].width_hz / narrowest_other,
                          0 < no_theta[1].width_hz / narrowest_other < 0.5, "1",
                          criterion="0 < ratio < 0.5 (a band remains, at most half as wide)",
                          note=f"Mode 2 without k_theta: {no_theta[1].f_min_hz:.4f}-{no_theta[1].f_max_hz:.4f} Hz"),
        Check.qualitative(FIGURE, "k_b = 0: Mode 1 lower edge", "the lower bounding frequency of Mode 1 becomes "
                          "zero when k_b = 0", no_b[0].f_min_hz, no_b[0].f_min_hz < ZERO_HZ, "Hz",
                          criterion=f"f < {ZERO_HZ:g} Hz (round-off)",
                          note="the in-phase translation of an unsupported train is a rigid-body motion"),
        Check.qualitative(FIGURE, "k_b = 0: Mode 1 width / widest of the other cases",
                          "the bands of both Modes 1 and 2 are wider than in the other cases", wider[0],
                          wider[0] > 1, "1", criterion="ratio > 1"),
        Check.qualitative(FIGURE, "k_b = 0: Mode 2 width / widest of the other cases",
                          "the bands of both Modes 1 and 2 are wider than in the other cases", wider[1],
                          wider[1] > 1, "1", criterion="ratio > 1"),
    ] + _transmission_view(out_dir, base)


def _transmission_view(out_dir: pathlib.Path, band_list) -> list[Check]:
    """The same bands seen through a finite train: last car's response to a force on the first."""
    train = ALL_SPRINGS.replace(n_cars=40, c_f=200.0, c_b=200.0)  # light damping keeps the peaks finite
    f_hz = np.linspace(0.4, 1.8, 1401)
    result = transmission(train, 2 * math.pi * f_hz)
    fig, axes = new_figure(2, 1, sharex=True, figsize=(7, 6))
    result.plot(ax=axes)
    for band in band_list:
        for ax in axes:
            ax.axvspan(band.f_min_hz, band.f_max_hz, color="C2", alpha=0.15, lw=0)
    axes[0].set_title("40 cars, vacuum, beta = 0.72 (shaded: infinite-train bands)", fontsize="medium")
    save(fig, out_dir / "fig04b_transmission.png")
    stop = 2 * math.pi * np.array([0.80])
    decay = float(transmission(train, stop).decay_db_per_car(5, 25)[0])
    expected = float(wavenumbers(train, stop).attenuation_db_per_car[0])
    inside = bands(train).contains(f_hz, rtol=1e-3)
    contrast = float(np.median(result.gain[inside]) / np.median(result.gain[~inside]))
    return [
        Check.verification(FIGURE, "40-car train at 0.80 Hz (stop band): decay per car, cars 5-25", decay,
                           expected, "dB/car", rtol=1e-3,
                           note="reference: the least attenuated decaying wave of the infinite train "
                                "(wavenumbers), an independent route"),
        Check.qualitative(FIGURE, "40-car train: median gain in bands / outside",
                          "waves can propagate freely (unattenuated) in the train, forward or backwards, only "
                          "within these two frequency bands", contrast, contrast > 1e3, "1",
                          criterion="the last car's median response inside the bands is > 1e3 (60 dB) above "
                                    "outside",
                          note="a 40-car finite train with light support damping (200 N s/m)"),
    ]


if __name__ == "__main__":
    script_main(run)
