"""Critical speed versus the number of cars, and the infinite-train limit."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from trainss import paper_k0, preset, stability_map, wave_loci
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main
from trainss.sweep import ONSET_CODES

FIGURE = "stab-ncars"
TITLE = "First critical speed versus the number of cars; the infinite train at k = pi"

PARAMS = preset("sakuma2008-table1-air")  # Fig. 8's conditions: C_N = C_T, k_theta = 0
CARS = np.arange(1, 17)
SPEEDS = np.arange(0.0, 451.0, 10.0)
MARKERS = {ONSET_CODES["flutter"]: "o", ONSET_CODES["divergence"]: "s"}


def _first_onsets(params, without=()):
    ds = stability_map(params, {"n_cars": CARS}, speeds=SPEEDS, without=without, scheduler="serial",
                       progress=False)
    return ds["critical_speed"].values, ds["onset_type"].values


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    v0 = PARAMS.dimensionless(k0=paper_k0("sakuma2008-table1-air")).velocity_scale
    cases = {
        "C_N = C_T, end terms off": (PARAMS, ("end_terms",)),
        "C_N = C_T, end terms on": (PARAMS, ()),
        "C_N = C_T/1.4, end terms off": (PARAMS.replace(C_N=PARAMS.C_T / 1.4), ("end_terms",)),
    }
    results = {name: _first_onsets(p, w) for name, (p, w) in cases.items()}
    infinite = {name: wave_loci(p, math.pi, SPEEDS).onsets for name, (p, w) in cases.items()}

    fig, ax = new_figure(figsize=(8.5, 5.2))
    for i, (name, (critical, kinds)) in enumerate(results.items()):
        ax.plot(CARS, critical, "-", color=f"C{i}", lw=0.8)
        for code, marker in MARKERS.items():
            pick = kinds == code
            ax.plot(CARS[pick], critical[pick], marker, color=f"C{i}", ls="none",
                    label=f"{name}: {'flutter' if code == 1 else 'divergence'}" if pick.any() else None)
        first = infinite[name][0]
        if name != "C_N = C_T, end terms on":  # the same infinite train as "end terms off"
            ax.axhline(first.U_mps, color=f"C{i}", ls="--", lw=0.8,
                       label=f"infinite train, k = pi ({name.split(',')[0]}): {first.type} {first.U_mps:.0f} m/s")
    ax.set_xlabel("number of cars N")
    ax.set_ylabel("first critical speed [m/s]")
    second = ax.secondary_yaxis("right", functions=(lambda U: U / v0, lambda u: u * v0))
    second.set_ylabel("u [1] (k0 = 1e4 N/m)")
    ax.legend(fontsize="small", loc="center right")
    ax.set_ylim(bottom=min(o[0].U_mps for o in infinite.values()) - 15.0)
    ax.grid(True, alpha=0.3)
    ax.set_title("Table 1 in a tunnel: finite trains (markers) and the infinite train (dashed)")
    save(fig, out_dir / "stab-ncars.png")

    off_critical, _off_kinds = results["C_N = C_T, end terms off"]
    on_critical, on_kinds = results["C_N = C_T, end terms on"]
    ratio_critical, _ratio_kinds = results["C_N = C_T/1.4, end terms off"]
    k_pi = next(o for o in infinite["C_N = C_T, end terms off"] if o.type == "divergence")
    ratio_pi = infinite["C_N = C_T/1.4, end terms off"][0]
    return [
        Check.quantitative(FIGURE, f"u of the first onset, N = {CARS[-1]}, end terms off (Fig. 8: infinite train, "
                           "k = pi)", "104", float(off_critical[-1] / v0), "1", approximate=True,
                           note="divergence; Part 2 reads u ~ 104 off Fig. 8 for the infinite train; the equations "
                                "give 103.1", see="two-reference-stiffnesses-k0"),
        Check.verification(FIGURE, "largest |finite - infinite| / infinite, N = 1..16, end terms off",
                           float(np.max(np.abs(off_critical - k_pi.U_mps)) / k_pi.U_mps), 0.0, "1", atol=1e-6,
                           note="with C_N = C_T and k_theta = 0 the support springs give every yaw pattern at least "
                                "2 beta^2 k_b l*^2 per car and the alternating (k = pi) pattern loads no coupler, so "
                                "every N diverges exactly at the infinite train's k = pi speed"),
        Check.context(FIGURE, "end terms on: largest N whose first onset is flutter",
                      int(CARS[on_kinds == ONSET_CODES["flutter"]].max()), "cars",
                      note=f"flutter at {on_critical[on_kinds == 1].min():.0f}-{on_critical[on_kinds == 1].max():.0f} "
                           "m/s for short trains (the tail's momentum-flux term feeds it); the tail feeds one car "
                           "while friction damps all N, so longer trains reach the divergence first "
                           f"({on_critical[-1]:.1f} m/s at N = {CARS[-1]})",
                      see="the-part-1-reconstruction-and-its-switches"),
        Check.context(FIGURE, f"C_N = C_T/1.4, end terms off: finite (N = {CARS[-1]}) over infinite k = pi flutter "
                      "speed", float(ratio_critical[-1] / ratio_pi.U_mps), "1",
                      note=f"both flutter; the finite train at {ratio_critical[-1]:.1f} m/s for every N = "
                           f"1..{CARS[-1]} (spread {np.ptp(ratio_critical):.2g} m/s: the single car's flutter from the "
                           f"circulatory C_T - C_N friction term), the infinite train at k = pi at "
                           f"{ratio_pi.U_mps:.1f} m/s; a finite train need not reach an infinite train's flutter "
                           "(waves growing in time may be convected out of a finite train)",
                      see="finite-trains-and-end-modes"),
    ]

if __name__ == "__main__":
    script_main(run)
