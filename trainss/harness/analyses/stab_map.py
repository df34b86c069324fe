"""A stability map: largest growth rate over speed and k_theta, saved as netCDF."""

from __future__ import annotations

import pathlib

import control
import numpy as np
import xarray as xr

from trainss import onsets, paper_k0, plant, preset, stability_map
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check, script_main
from trainss.plots import plot_stability_map

FIGURE = "stab-map"
TITLE = "Stability map of the 5-car train over U and k_theta (Table 1 in a tunnel)"

PARAMS = preset("sakuma2008-table1-air")
SWEEP = {"U": np.arange(0.0, 401.0, 5.0), "k_theta": np.arange(0.0, 6.0e7 + 1.0, 5.0e6)}  # the CLI example
STEP = 0.5  # m/s either side of the reported critical speed for the eigenvalue check


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    out_dir = pathlib.Path(out_dir)
    out = out_dir / "stab-map.nc"
    ds = stability_map(PARAMS, SWEEP, scheduler="serial", out=out, progress=False)
    fig, ax = new_figure(figsize=(8, 5.5))
    plot_stability_map(ds, ax=ax)
    ax.set_xlabel("k_theta [N m/rad]")
    ax.set_title("largest Re s [1/s] (red grows); black: first critical speed")
    save(fig, out_dir / "stab-map.png")

    reread = xr.load_dataset(out, engine="scipy")
    identical = reread.identical(ds)
    direct = onsets(PARAMS, SWEEP["U"])[0]
    from_map = float(ds["critical_speed"].sel(k_theta=0.0))
    growth = [float(np.max(control.poles(plant(PARAMS.replace(U=from_map + side * STEP))).real))
              for side in (-1, 1)]
    v0 = PARAMS.dimensionless(k0=paper_k0("sakuma2008-table1-air")).velocity_scale
    unstable_share = float((ds["max_real_part"] > 0).mean())
    return [
        Check.verification(FIGURE, "k_theta = 0: first critical speed, map vs onsets()", from_map, direct.U_mps, "m/s",
                           rtol=1e-6, note="the map runs the same bisection per column: a plumbing check"),
        Check.verification(FIGURE, "k_theta = 0: dense eigenvalues either side of the map's critical speed",
                           f"{growth[0]:.2e} / {growth[1]:.2e}", None, "1/s", passed=growth[0] < 0 < growth[1],
                           criterion=f"largest Re s of the plant's poles < 0 at U - {STEP:g} m/s and > 0 at "
                                     f"U + {STEP:g} m/s",
                           note="an independent route: control.poles of the state-space plant, no bisection"),
        Check.context(FIGURE, "k_theta = 0: first onset as u (k0 = 1e4)", from_map / v0, "1",
                      note=f"{direct.type}; a result of the reconstructed end terms, not a paper value",
                      see="the-part-1-reconstruction-and-its-switches"),
        Check.verification(FIGURE, "netCDF-3 file read back identical to the Dataset",
                           "identical" if identical else "different", "identical", passed=identical,
                           criterion="xarray.Dataset.identical after a round trip",
                           note=f"{out.name}: engine='scipy', complex eigenvalues as real/imaginary variables"),
        Check.context(FIGURE, "share of the (U, k_theta) map that is unstable", unstable_share, "1",
                      note="k_theta moves the tail-driven flutter little (first critical speed "
                           f"{float(ds['critical_speed'].min()):.0f}-{float(ds['critical_speed'].max()):.0f} m/s over "
                           "the map); the unstable band above it is the flutter, the top rows the divergence"),
    ]


if __name__ == "__main__":
    script_main(run)
