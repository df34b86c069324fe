"""Part 2 Fig. 11: response of the Table-2 train to a travelling force of wavelength 17.5 m.

The paper integrates Eq. (24) by RK4 with a step of 0.01 in tau = Omega0 t
(k0 = k_b = 3.53e5 N/m, Omega0 = 11.56 1/s) from rest, the force on all five
cars from t = 0, and shows tau = 0..30 (the study shared with Figs. 12, 13 and
15: `trainss.harness.analyses._travelling_force`).
"""

from __future__ import annotations

import pathlib

from trainss.harness.analyses._travelling_force import (
    NEGLIGIBLE,
    TAU_TRANSIENT,
    common_checks,
    draw_mode_shapes,
    draw_time_histories,
    order_of_magnitude,
    same_size,
    settles_about,
    study,
)
from trainss.harness.report import Check, script_main

FIGURE = "fig11"
TITLE = "Response to a travelling force, lambda_E = 17.5 m (Table 2)"


def run(out_dir: pathlib.Path, fast: bool = False) -> list[Check]:
    s = study(17.5)
    draw_time_histories(s, out_dir / "fig11.png")
    draw_mode_shapes(s, out_dir / "fig11d.png", [0.0, 0.25, 0.5, 0.75])
    checks = common_checks(s, FIGURE, 0.43, "paper: 2 pi (1.43), i.e. 0.43 cycle", ("y",))
    yaw_over_y = s.largest("alpha") / s.largest("y")
    steady_yaw = float((12.5 * s.steady.alpha_amplitude).max() / s.steady.y_amplitude.max())
    checks += [
        same_size(s, FIGURE, "y", "the steady-state lateral translational displacement of each car has the same "
                  "magnitude"),
        Check.qualitative(FIGURE, "largest yaw l*|alpha| over largest |y|, whole run", "the rotational motion is "
                          "approximately zero for all time", yaw_over_y, yaw_over_y < NEGLIGIBLE, "1",
                          criterion=f"< {NEGLIGIBLE:g} over the whole run",
                          note=f"steady state: {steady_yaw:.4f}; what remains comes through the couplers and the "
                               "aerodynamic stiffness, the yaw moment itself is zero"),
        order_of_magnitude(s, FIGURE, "y"),
        settles_about(s, FIGURE, "y", TAU_TRANSIENT, "from t = 0 to 20, transient responses are clearly observed "
                      "for all five cars"),
        Check.qualitative(FIGURE, "direction of each car's first lateral motion", "Cars 1 and 3 move in the "
                          "positive direction and Cars 2 and 5 in the negative direction",
                          s.first_motion_signs("y"), s.first_motion_signs("y").split()[4] == "5-"
                          and s.first_motion_signs("y").split()[:3] == ["1+", "2-", "3+"],
                          criterion="cars 1, 3 first move +, cars 2, 5 first move - (car 4 is not named)",
                          note="the force at t = 0 is Fy_j = F sin(k l*) cos(k L_j), signs + - + - +; the "
                               "paper's car 5 contradicts the force it describes",
                          see="first-motion-signs-of-fig-11"),
    ]
    return checks


if __name__ == "__main__":
    script_main(run)
