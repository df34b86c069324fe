"""Part 2 Fig. 12: response of the Table-2 train to a travelling force of wavelength 25 m."""

from __future__ import annotations

import pathlib

from trainss.harness.analyses._travelling_force import (
    NEGLIGIBLE,
    common_checks,
    draw_mode_shapes,
    draw_time_histories,
    same_size,
    settles_about,
    study,
)
from trainss.harness.report import Check, script_main

FIGURE = "fig12"
TITLE = "Response to a travelling force, lambda_E = 25 m (Table 2)"
MUCH_SMALLER = 0.5  # "considerably smaller": at most half


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    s = study(25.0)
    draw_time_histories(s, out_dir / "fig12.png", panels=("y", "alpha", "alpha-steady"))
    draw_mode_shapes(s, out_dir / "fig12d.png", [0.0, 0.25, 0.5, 0.75])
    checks = common_checks(s, FIGURE, None, "paper: 2 pi, all cars in phase (a lag of 0 or 1 cycle)", ("alpha",))
    y_over_yaw = s.largest("y") / s.largest("alpha")
    lateral_vs_17_5 = s.largest("y") / study(17.5).largest("y")
    transient = s.transient_ratio("alpha")
    checks += [
        same_size(s, FIGURE, "alpha", "the five cars all move in-phase with each other ... all cars move in the "
                  "same way"),
        Check.qualitative(FIGURE, "largest |y| over largest yaw l*|alpha|, whole run", "each car when subject to a "
                          "travelling aerodynamic force of wavelength 25 m shows only rotational motion", y_over_yaw,
                          y_over_yaw < NEGLIGIBLE, "1", criterion=f"< {NEGLIGIBLE:g} over the whole run",
                          note="the lateral force is zero at lambda_E = l_car; the couplers pass a little lateral "
                               "motion on"),
        Check.qualitative(FIGURE, "largest |y| over that for lambda_E = 17.5 m", "the transient lateral responses "
                          "of all the cars are considerably smaller than those for lambda_E = 17.5 m",
                          lateral_vs_17_5, lateral_vs_17_5 <= MUCH_SMALLER, "1",
                          criterion=f"ratio <= {MUCH_SMALLER:g}"),
        Check.context(FIGURE, "transient peak over steady amplitude, alpha, tau < 20", transient, "1",
                      note="the paper calls it 'the large transient motion in the rotational direction'"),
        settles_about(s, FIGURE, "alpha", 15.0, "from t = 0 to 15, rotational responses are clearly observed ... "
                      "the large transient motion in the rotational direction damps out very quickly"),
        Check.qualitative(FIGURE, "direction of each car's first yaw motion", "All cars move in the negative "
                          "direction and then slightly in the positive direction", s.first_motion_signs("alpha"),
                          all(sign.endswith("-") for sign in s.first_motion_signs("alpha").split()),
                          criterion="every car's first yaw excursion (beyond 10 % of its peak) is negative"),
    ]
    return checks


if __name__ == "__main__":
    script_main(run)
