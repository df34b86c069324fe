"""Part 2 Figs. 13 and 14: response to a travelling force of wavelength 30 m (Table 2)."""

from __future__ import annotations

import pathlib

import numpy as np

from trainss.harness.analyses._travelling_force import (
    LAG_ATOL,
    TAU_STEADY,
    Study,
    common_checks,
    draw_mode_shapes,
    draw_time_histories,
    quarter_cycle_checks,
    same_size,
    study,
)
from trainss.harness.report import Check, script_main

FIGURE = "fig13"
TITLE = "Response to a travelling force, lambda_E = 30 m (Table 2; also Fig. 14)"
TYPO = "the-30-m-phase-lag-typo"
LARGE = 2.0  # "large transient": at least twice the steady amplitude


def transient_checks(s: Study, figure: str) -> list[Check]:
    checks = []
    for c in ("y", "alpha"):
        ratio, settle = s.transient_ratio(c), s.settling_tau(c)
        checks.append(Check.qualitative(
            figure, f"transient then steady state, {c}", "initially, transient responses are clearly observed for "
            "all cars in both directions. Eventually, the large transient response damps out", ratio,
            ratio >= LARGE and settle <= TAU_STEADY, "1",
            criterion=f"peak over tau < 20 >= {LARGE:g} x the steady amplitude, and within 5 % of the steady "
                      f"state by tau = {TAU_STEADY:g}",
            note=f"within 5 % from tau = {settle:.1f}", see="transient-size-and-duration"))
    return checks


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    s = study(30.0)
    draw_time_histories(s, out_dir / "fig13.png", panels=("y", "alpha", "y-steady", "alpha-steady"))
    draw_mode_shapes(s, out_dir / "fig14a.png", np.arange(4) / 4)
    draw_mode_shapes(s, out_dir / "fig14b.png", np.arange(6) / 6)
    checks = common_checks(
        s, FIGURE, 5 / 6, "the text's 2 pi (2/3) is a typo for 2 pi (5/6) = 2 pi 25/30; its own Fig. 14(b) shows "
        "the back car leading by 1/6, i.e. a lag of 5/6", ("y", "alpha"), see=TYPO)
    checks += [
        Check.quantitative(FIGURE, "phase lag as printed in the text, y (steady, interior)", 2 / 3,
                           s.interior_lag("y", 2 / 3), "cycle", atol=LAG_ATOL,
                           note="2 pi l_car / lambda_E = 2 pi (5/6): the printed 2/3 is a typo", see=TYPO),
        Check.quantitative(FIGURE, "apparent lead of the back car (Fig. 14b), y", 1 / 6,
                           1 - s.interior_lag("y", 5 / 6), "cycle", atol=LAG_ATOL,
                           note="1 - 5/6: the motion seems to run from tail to head"),
        same_size(s, FIGURE, "y", "the steady-state responses of the cars are of the same magnitude but with a "
                  "phase difference between their motions"),
        same_size(s, FIGURE, "alpha", "the steady-state responses of the cars are of the same magnitude but with a "
                  "phase difference between their motions"),
    ]
    return checks + quarter_cycle_checks(s, FIGURE) + transient_checks(s, FIGURE)


if __name__ == "__main__":
    script_main(run)
