"""Benchmark: an active suspension for a 16-car train, LQG on the tail car, 21 schedule speeds.

Run ``python benchmarks/bench_active.py`` (from the repository root). Times
`trainss.design_active` (Table 2's cars, 16 of them, actuators and sensors on
the tail car, schedule speeds 0:400:20, check step 2 m/s, margins at every
schedule speed and between, the certificate between the check speeds) and,
in the same run, the replaced path's two costly parts on the same design:

- the closed loop built by `control.interconnect` from `trainss.plant` and
  the controller at every check speed, and its eigenvalues;
- the statistics of every car's W_d-weighted floor accelerations and strokes
  by `trainss.lti_response` of that closed loop with the W_d states (the
  replaced path took them at the design speed only).

A baseline too slow to run at all check speeds is timed on as many as fit in
its budget and scaled linearly (a per-speed loop). The goal:
under 60 s on 2 cores.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import control
import numpy as np

from trainss import design_active, lti_response, plant, preset, speed_model

GOAL_S = 60.0


def _baseline_loop(design, U: float, groups) -> control.StateSpace:
    """The replaced path's closed loop: `control.interconnect` of the train and the controller by names."""
    train = plant(speed_model(design.params), tuple(dict.fromkeys(list(groups) + ["strokes", "supports", "floor"])),
                  U=U, inputs=("forces", "actuators"), actuators=design.actuators, name="train")
    controller = design.controller(U)
    wanted = {"a_wd_front", "a_wd_centre", "a_wd_rear", "d_front", "d_rear"}
    names = [n for n in train.output_labels if n.split("[")[0] in wanted] if groups else [train.output_labels[0]]
    forces = [n for n in train.input_labels if n.startswith(("Fy", "Mz"))]
    return control.interconnect([train, controller], inplist=forces, inputs=forces, outlist=names, outputs=names,
                                check_unused=False)


def measure(n_cars: int = 16, budget_s: float = 30.0, speed_step: float = 20.0) -> dict:
    """Our time and the replaced path's (its eigen loop scaled from ``budget_s``), with their agreement."""
    params = preset("sakuma2008-table2", n_cars=n_cars)
    clock = time.perf_counter()
    design = design_active(params, speeds=np.arange(0.0, 401.0, speed_step), actuators=[n_cars])
    ours = time.perf_counter() - clock
    check = design.check_speeds_mps
    clock, done, worst = time.perf_counter(), 0, -math.inf
    for U in check:
        loop = _baseline_loop(design, float(U), ())
        worst = max(worst, float(np.max(np.linalg.eigvals(np.asarray(loop.A)).real)))
        done += 1
        if time.perf_counter() - clock > budget_s:
            break
    eigen_s = (time.perf_counter() - clock) * check.size / done
    clock = time.perf_counter()
    loop = _baseline_loop(design, float(params.U), ("comfort", "strokes"))
    statistics = lti_response(loop, params)
    statistics_s = time.perf_counter() - clock
    rms = dict(zip(statistics.outputs, statistics.rms))
    # the replaced path's statistics left the sensor noise out: the field's share of ours is what it computed
    tail = f"a_wd_rear[{n_cars}]"
    return {"n_cars": n_cars, "n_speeds": int(design.schedule_speeds_mps.size), "check_speeds": int(check.size),
            "ours_s": ours, "baseline_eigen_s": eigen_s, "baseline_eigen_speeds": done,
            "baseline_statistics_s": statistics_s, "baseline_s": eigen_s + statistics_s,
            "abscissa_difference": abs(worst - float(np.max(design.closed_loop_abscissa[:done]))),
            "tail_field_rms": float(rms[tail]), "tail_reported_rms": float(design.active_wd_rms_mps2[n_cars - 1, 2]),
            "certified": bool(design.certificate.certified), "certificate_nodes": design.certificate.nodes,
            "not_proved_mps": design.certificate.failed_mps,
            "ill_conditioned_mps": design.certificate.ill_conditioned_mps,
            "stable": design.stable}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cars", type=int, default=16, help="cars (default 16)")
    parser.add_argument("--budget", type=float, default=30.0, help="seconds for the baseline's eigen loop")
    args = parser.parse_args(argv)
    load = os.getloadavg()[0]
    r = measure(args.cars, args.budget)
    print(f"load average {load:.1f} at start, {os.getloadavg()[0]:.1f} at end (2 shared cores)")
    print(f"design_active, {r['n_cars']} cars, LQG on the tail car, {r['n_speeds']} schedule speeds, "
          f"{r['check_speeds']} check speeds: {r['ours_s']:.1f} s (goal < {GOAL_S:.0f} s); certified "
          f"{r['certified']} ({r['certificate_nodes']} eigen-solves), stable {r['stable']}")
    if r["not_proved_mps"]:
        print("not proved on " + ", ".join(f"[{a:.2f}, {b:.2f}]" for a, b in r["not_proved_mps"]) + " m/s, of which "
              "the loop's eigenbasis too ill-conditioned on "
              + (", ".join(f"[{a:.2f}, {b:.2f}]" for a, b in r["ill_conditioned_mps"]) or "none"))
    print(f"replaced path: interconnect + eigvals at every check speed {r['baseline_eigen_s']:.1f} s "
          f"(timed on {r['baseline_eigen_speeds']}, scaled) + every car's statistics with W_d states "
          f"{r['baseline_statistics_s']:.1f} s = {r['baseline_s']:.1f} s, "
          f"{r['baseline_s'] / r['ours_s']:.1f}x our whole design (these two parts alone, not its design); "
          f"largest Re(s) differs by {r['abscissa_difference']:.1e} 1/s")
    print(f"tail car rear a_Wd RMS: field only (the replaced path) {r['tail_field_rms']:.5f}, with the sensor noise "
          f"(ours) {r['tail_reported_rms']:.5f} m/s^2")
    return 0


if __name__ == "__main__":
    sys.exit(main())
