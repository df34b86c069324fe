"""Part 2 Figs. 15 and 16(a): response to a travelling force of wavelength 33.3 m (Table 2)."""

from __future__ import annotations

import pathlib

import numpy as np

from trainss.harness.analyses._travelling_force import (
    LAG_ATOL,
    common_checks,
    draw_mode_shapes,
    draw_time_histories,
    order_of_magnitude,
    quarter_cycle_checks,
    same_size,
    study,
)
from trainss.harness.report import Check, script_main

FIGURE = "fig15"
TITLE = "Response to a travelling force, lambda_E = 33.3 m (Table 2; also Fig. 16a)"
IDENTICAL = 0.02  # "identical": amplitudes within 2 %


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    s = study(33.3)
    draw_time_histories(s, out_dir / "fig15.png", panels=("y", "alpha", "y-steady", "alpha-steady"))
    draw_mode_shapes(s, out_dir / "fig16a.png", np.arange(4) / 4)
    checks = common_checks(s, FIGURE, 0.75, "paper: 2 pi (3/4); 25/33.3 = 0.7508", ("y", "alpha"))
    y = s.steady.y_hat[0]
    phase_1_vs_5 = float(np.angle(y[0] / y[4]) / (2 * np.pi))
    size_5_vs_1 = float(abs(y[4]) / abs(y[0]))
    claim = "the motion of Car 1 and Car 5 are identical because of the phase difference 2 pi (3/4)"
    checks += [
        Check.qualitative(FIGURE, "y: phase of car 1 minus car 5", claim, phase_1_vs_5,
                          abs(phase_1_vs_5) <= LAG_ATOL, "cycle", criterion=f"|difference| <= {LAG_ATOL} cycle",
                          note="4 x 3/4 = 3 cycles; 25 x 4 / 33.3 = 3.003 cycles, so 0.003 cycle remains"),
        Check.qualitative(FIGURE, "y: amplitude of car 5 over car 1", claim, size_5_vs_1,
                          abs(size_5_vs_1 - 1) <= IDENTICAL, "1", criterion=f"within {IDENTICAL:.0%} of 1",
                          note="the end cars differ only by the tail's f_t = 0.8 and base-drag terms and the "
                               "force phase"),
        same_size(s, FIGURE, "alpha", "the displacements of each car behave in almost the same way, with some "
                  "phase difference between them"),
        order_of_magnitude(s, FIGURE, "y"),
    ]
    return checks + quarter_cycle_checks(s, FIGURE)


if __name__ == "__main__":
    script_main(run)
