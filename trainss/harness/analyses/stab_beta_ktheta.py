"""Critical speed versus support spacing beta and rotational coupler k_theta."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from trainss import preset, stability_map, wave_loci
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main
from trainss.plots import plot_stability_map
from trainss.sweep import ONSET_CODES

FIGURE = "stab-beta-ktheta"
TITLE = "First critical speed versus beta and k_theta (Table 1 in a tunnel)"

PARAMS = preset("sakuma2008-table1-air")
BETAS = np.round(np.arange(0.3, 1.01, 0.1), 2)
K_THETAS = np.linspace(0.0, 6.0e7, 7)
SPEEDS = np.arange(0.0, 801.0, 10.0)
DIVERGENCE_SPEEDS = np.arange(300.0, 801.0, 10.0)  # the infinite train is stable below (Part 2, Fig. 8)
LONG = 12  # cars of the "long train" curves


def _closed_form_k_pi(p, k_theta):
    """Infinite train, k = pi: 2 beta^2 k_b l*^2 + 4 k_theta = 2 chi M0 U^2 l* (det K(pi) = 0)."""
    half = p.car_length / 2
    return np.sqrt((p.beta**2 * p.k_b * half**2 + 2 * k_theta) / (p.confinement * p.fluid_mass_per_length * half))


def _closed_form_k_0(p):
    """Infinite train, k = 0: 2 beta^2 k_b l*^2 + 4 k_eta l*^2 = 2 chi M0 U^2 l*."""
    half = p.car_length / 2
    return math.sqrt((p.beta**2 * p.k_b + 2 * p.k_eta) * half / (p.confinement * p.fluid_mass_per_length))


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    grid = stability_map(PARAMS, {"beta": BETAS, "k_theta": K_THETAS}, speeds=SPEEDS, scheduler="serial",
                         progress=False)
    one_car = stability_map(PARAMS.replace(n_cars=1), {"beta": BETAS}, speeds=SPEEDS, without="end_terms",
                            scheduler="serial", progress=False)
    long_off = stability_map(PARAMS.replace(n_cars=LONG), {"k_theta": K_THETAS}, speeds=SPEEDS,
                             without="end_terms", scheduler="serial", progress=False)
    # the lowest infinite-train divergence over k is at the smallest k once k_theta > 0 (and at k = pi for
    # k_theta = 0): the fast mode keeps only those two
    wavenumbers = np.array([0.02, 1.0] if fast else [0.02, 0.1, 0.25, 0.5, 1.0]) * math.pi
    infinite_min = [min(o.U_mps for k in wavenumbers
                        for o in wave_loci(PARAMS.replace(k_theta=float(kt)), k, DIVERGENCE_SPEEDS).onsets[:1])
                    for kt in K_THETAS]

    fig, axes = new_figure(2, 2, figsize=(12, 9))
    axes = axes.ravel()
    ax = axes[0]
    critical = grid["critical_speed"].transpose("k_theta", "beta").values
    kinds = grid["onset_type"].transpose("k_theta", "beta").values
    mesh = ax.pcolormesh(BETAS, K_THETAS / 1e6, critical, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="first critical speed [m/s]")
    ax.set_xlabel("beta [1]")
    ax.set_ylabel("k_theta [MN m/rad]")
    ax.set_title("5 cars, end terms on: first critical speed")
    ax = axes[1]
    ax.plot(K_THETAS / 1e6, long_off["critical_speed"], "C0o-", label=f"{LONG} cars, end terms off")
    ax.plot(K_THETAS / 1e6, _closed_form_k_pi(PARAMS, K_THETAS), "k--", label="infinite train, k = pi")
    ax.plot(K_THETAS / 1e6, infinite_min, "k:", label="infinite train, lowest over k")
    ax.set_xlabel("k_theta [MN m/rad]")
    ax.set_ylabel("first critical speed [m/s] (divergence)")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    ax.set_title("beta = 0.72: finite versus infinite train")
    ax = axes[2]
    expected_one = [_closed_form_k_pi(PARAMS.replace(beta=float(b)), 0.0) for b in BETAS]
    ax.plot(BETAS, one_car["critical_speed"], "C0o", label="1 car, end terms off (computed)")
    ax.plot(BETAS, expected_one, "k-", lw=0.8, label="closed form beta sqrt(k_b l*/(chi M0))")
    ax.plot(BETAS, grid["critical_speed"].sel(k_theta=0.0), "C1s-", label="5 cars, end terms on, k_theta = 0")
    ax.set_xlabel("beta [1]")
    ax.set_ylabel("first critical speed [m/s]")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    ax.set_title("effect of the support spacing")
    ax = axes[3]
    scaled = grid.assign_coords(k_theta=grid["k_theta"] / 1e6)
    scaled["k_theta"].attrs["units"] = "MN m/rad"
    plot_stability_map(scaled.transpose("k_theta", "beta", ...), variable="onset_type", ax=ax)
    ax.set_title("5 cars, end terms on: type of the first onset")
    save(fig, out_dir / "stab-beta-ktheta.png")

    one_car_error = np.max(np.abs(one_car["critical_speed"].values - expected_one) / expected_one)
    gap = long_off["critical_speed"].values[1:] / np.asarray(infinite_min)[1:]
    flutter_share = float(np.mean(kinds == ONSET_CODES["flutter"]))
    return [
        Check.verification(FIGURE, "1 car, end terms off: divergence speed vs closed form (beta 0.3..1)",
                           float(one_car["critical_speed"].values[-1]), float(expected_one[-1]), "m/s", rtol=1e-6,
                           note=f"closed form (rotational support stiffness = Munk moment); largest relative error "
                                f"over beta {one_car_error:.1e}"),
        Check.verification(FIGURE, f"{LONG} cars, end terms off, k_theta = 0: divergence vs infinite k = pi",
                           float(long_off["critical_speed"].values[0] / _closed_form_k_pi(PARAMS, 0.0)), 1.0, "1",
                           rtol=1e-6,
                           note="equal: with k_theta = 0 the lowest pattern is the alternating yaw of k = pi"),
        Check.context(FIGURE, f"{LONG} cars, end terms off, k_theta > 0: divergence over the infinite train's lowest",
                      float(gap.min()), "1",
                      note=f"{gap.min():.3f}-{gap.max():.3f}: with k_theta > 0 the finite train diverges below every "
                           "infinite-train wave (k = 0 is lowest there, sqrt((beta^2 k_b + 2 k_eta) l*/(chi M0)) = "
                           f"{_closed_form_k_0(PARAMS):.1f} m/s): the end cars, with one coupler each, carry a "
                           "localised mode that the infinite train does not have", see="finite-trains-and-end-modes"),
        Check.context(FIGURE, "5 cars, end terms on: share of (beta, k_theta) points whose first onset is flutter",
                      flutter_share, "1",
                      note="the tail-driven flutter is first wherever the divergence (raised by beta and k_theta) is "
                           "higher than the flutter speed", see="the-part-1-reconstruction-and-its-switches"),
    ]

if __name__ == "__main__":
    script_main(run)
