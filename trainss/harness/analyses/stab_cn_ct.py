"""Part 1's result: the finite train flutters, and C_N/C_T sets the speed."""

from __future__ import annotations

import pathlib

import numpy as np

from trainss import eigen_loci, onsets, paper_k0, preset, stability_map
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main

FIGURE = "stab-cn-ct"
TITLE = "Critical speed of the 5-car train versus C_N/C_T and gamma (Table 1 in a tunnel)"

PARAMS = preset("sakuma2008-table1-air")  # C_N = C_T = 0.01288, end terms f_t = 0.8, C_b = 0.157
SPEEDS = np.arange(0.0, 451.0, 5.0)
RATIOS = np.linspace(0.4, 1.6, 13)  # C_N/C_T with C_T fixed
GAMMAS = (0.0, 0.25, 0.81)  # the candidate readings of (epsilon - 1)/r_h
EARLIER_U = {0.0: "65", 0.25: "62.5", 0.81: "52"}  # an earlier implementation of the same reconstruction
CONSIDERABLE = 0.1  # "a considerable effect": the flutter speed moves by 10 % or more over the swept ratios
RECONSTRUCTION = "the-part-1-reconstruction-and-its-switches"


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    v0 = PARAMS.dimensionless(k0=paper_k0("sakuma2008-table1-air")).velocity_scale
    ds = stability_map(PARAMS, {"C_N": RATIOS * PARAMS.C_T}, speeds=SPEEDS, scheduler="serial", progress=False)
    critical = ds["critical_speed"].values
    by_gamma = {g: onsets(PARAMS.replace(gamma=g), SPEEDS)[0] for g in GAMMAS}
    first = by_gamma[0.0]
    loci = eigen_loci(PARAMS, np.arange(150.0, 300.0, 2.0 if fast else 1.0))

    fig, axes = new_figure(2, 2, figsize=(11, 8))
    ax = axes[0, 0]
    ax.plot(RATIOS, critical, "C0o-")
    ax.axvline(1.0, color="0.6", ls=":")
    ax.axvline(1 / 1.4, color="0.6", ls=":")
    ax.set_xlabel("C_N / C_T [1] (C_T = 0.01288; dotted: Table 1's two cases)")
    ax.set_ylabel("first critical speed [m/s] (all flutter)")
    ax.secondary_yaxis("right", functions=(lambda U: U / v0, lambda u: u * v0)).set_ylabel("u [1] (k0 = 1e4 N/m)")
    ax.grid(True, alpha=0.3)
    ax.set_title("flutter speed versus C_N/C_T")
    ax = axes[0, 1]
    energy = first.energy_per_cycle
    names = [k for k, v in energy.items() if abs(v) > 1e-9 * max(map(abs, energy.values()))]
    ax.bar(names, [energy[k] / 1e3 for k in names], color=["C3" if energy[k] > 0 else "C0" for k in names])
    ax.set_ylabel("energy fed per cycle [kJ]\n(1 m end amplitude; red feeds the mode)")
    ax.set_title(f"energy per cycle, critical mode ({first.U_mps:.1f} m/s, {first.f_hz:.3f} Hz)")
    ax.grid(True, axis="y", alpha=0.3)
    ax = axes[1, 0]
    cars = np.arange(1, PARAMS.n_cars + 1)
    ax.plot(cars, np.abs(first.shape[0::2]), "C0o-", label="|y_j|")
    ax.plot(cars, np.abs(first.shape[1::2]) * PARAMS.car_length / 2, "C1s-", label="l* |alpha_j|")
    ax.set_xticks(cars)
    ax.set_xlabel("car (1 = head)")
    ax.set_ylabel("critical mode amplitude [m]")
    ax.legend()
    ax.grid(True, alpha=0.3)
    ax = axes[1, 1]
    for m in range(loci.eigenvalues.shape[1]):
        ax.plot(loci.values, loci.eigenvalues[:, m].real, lw=0.8)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylim(-0.01, 0.01)
    ax.set_xlabel("U [m/s]")
    ax.set_ylabel("Re s [1/s] (> 0 grows)")
    ax.set_title("eigenvalue loci through the flutter")
    ax.grid(True, alpha=0.3)
    fig.suptitle("Part 1: the 5-car train in a tunnel (Table 1, end terms on) loses stability by flutter")
    save(fig, out_dir / "stab-cn-ct.png")
    fig, axes = new_figure(2, 1, sharex=True, figsize=(7, 6))
    loci.plot(ax=axes)
    save(fig, out_dir / "stab-cn-ct-loci.png", dpi=100)
    fig, ax = new_figure(figsize=(7.5, 5.5))
    loci.root_locus(ax=ax)
    save(fig, out_dir / "stab-cn-ct-root-locus.png", dpi=100)

    index_one = int(np.argmin(np.abs(RATIOS - 1.0)))
    ratio_14 = onsets(PARAMS.replace(C_N=PARAMS.C_T / 1.4), SPEEDS)[0]
    swing = float(np.ptp(critical) / critical.min())
    checks = [
        Check.qualitative(FIGURE, "type of the first loss of stability", "Part 1 (abstract): the finite train "
                          "loses stability by flutter", first.type, first.type == "flutter",
                          criterion="the first onset of the 5-car Table 1 train in the tunnel is a flutter",
                          note="the tail's (1 - f_t) momentum-flux term feeds it (energy panel); the end terms are "
                               "reconstructed", see=RECONSTRUCTION),
        Check.context(FIGURE, "C_N/C_T = 1: first flutter speed", float(critical[index_one]), "m/s",
                      note="Part 1's number is not available; a result of the reconstruction", see=RECONSTRUCTION),
        Check.context(FIGURE, "C_N/C_T = 1/1.4 (Table 1's other case): first flutter speed", ratio_14.U_mps, "m/s",
                      note="a lower C_N both lowers the friction damping (prop. to C_N) and switches on the "
                           "circulatory static-friction term (prop. to C_T - C_N): the train flutters earlier",
                      see=RECONSTRUCTION),
        Check.qualitative(FIGURE, "flutter speed swing over C_N/C_T = 0.4..1.6", "the ratio between C_T and C_N ... "
                          "has a considerable effect on the stability of the train, as shown in Part I", swing,
                          swing >= CONSIDERABLE, "1",
                          criterion=f"(largest - smallest)/smallest first flutter speed >= {CONSIDERABLE:g}",
                          note=f"{critical.min():.0f}-{critical.max():.0f} m/s; between Table 1's two cases (1 and "
                               f"1/1.4) it moves by {100 * (1 - ratio_14.U_mps / critical[index_one]):.1f} %",
                          see=RECONSTRUCTION),
        Check.context(FIGURE, "C_N/C_T of the highest flutter speed (grid 0.4:0.1:1.6)",
                      float(RATIOS[int(np.argmax(critical))]), "1",
                      note="the flutter speed is not monotonic in C_N/C_T: below the optimum the static friction "
                           "term (C_T - C_N > 0) and the weaker friction damping destabilise, above it the static "
                           "term changes sign and destabilises again"),
    ]
    checks.extend(Check.context(
        FIGURE, f"u_cr (k0 = 1e4), gamma = {gamma}", by_gamma[gamma].U_mps / v0, "1",
        note=f"an earlier, independent implementation of the same reconstruction gave about {EARLIER_U[gamma]}",
        see="the-pressure-gradient-group-gamma") for gamma in GAMMAS)
    checks.append(Check.context(
        FIGURE, "energy fed per cycle by the tail term / dissipated by friction",
        energy["tail"] / -energy["friction_damping"],
        "1", note="the tail's (1 - f_t) momentum-flux term feeds the flutter; friction damping and the tail base drag "
                  f"absorb it (base drag {energy['base_drag']:.0f} J, friction {energy['friction_damping']:.0f} J, "
                  f"tail {energy['tail']:.0f} J per cycle)", see=RECONSTRUCTION))
    return checks


if __name__ == "__main__":
    script_main(run)
