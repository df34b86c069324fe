"""Independent routes to an active design's loop, for the tests: python-control's interconnect, not ours."""

from __future__ import annotations

import control
import numpy as np

from trainss import h2_norm, lti_response
from trainss.active.schedule import generalized_plant


def interconnected(design, U: float, with_noise: bool = False) -> control.StateSpace:
    """The train with its hardware and the controller at U, closed by `control.interconnect` (names).

    Inputs: the generalized forces, then (``with_noise``) one white-noise input per measurement added
    to it; outputs: the plant's performance outputs (W_d-weighted floor accelerations, strokes, forces).
    """
    P = design.schedule.plant(U)
    K = design.controller(U)
    measurements, commands = list(K.input_labels), list(K.output_labels)
    forces = [name for name in P.input_labels if name not in commands]
    performance = list(P.output_labels)
    P = control.ss(P.A, P.B, P.C, P.D, inputs=P.input_labels, outputs=P.output_labels, name="train")
    K = control.ss(K.A, K.B, K.C, K.D, inputs=measurements, outputs=commands, name="controller")
    noise = control.ss([], [], [], np.eye(len(measurements)), inputs=[f"n[{i}]" for i in range(len(measurements))],
                       outputs=[f"nn[{i}]" for i in range(len(measurements))], name="noise")
    connections = [[f"controller.{m}", f"train.{m}"] + ([f"noise.nn[{i}]"] if with_noise else [])
                   for i, m in enumerate(measurements)]
    connections += [[f"train.{u}", f"controller.{u}"] for u in commands]
    inputs = [f"train.{f}" for f in forces] + ([f"noise.n[{i}]" for i in range(len(measurements))]
                                               if with_noise else [])
    names = forces + ([f"n[{i}]" for i in range(len(measurements))] if with_noise else [])
    systems = [P, K] + ([noise] if with_noise else [])
    return control.interconnect(systems, connections=connections, inplist=inputs, inputs=names,
                                outlist=[f"train.{z}" for z in performance], outputs=performance,
                                check_unused=False)


def field_and_noise_rms(design, U: float) -> dict:
    """RMS of every performance output of the interconnected loop: the field's (lti_response) and the
    noise's (H2 norm per output, each measurement's noise of intensity density^2 / 2)."""
    loop = interconnected(design, U, with_noise=True)
    params = design.params.replace(U=U)
    field = lti_response(loop, params, design.field)
    layout = design.schedule.setting.layout
    intensity = layout.noise_density() ** 2 / 2
    noise_inputs = [loop.input_labels.index(f"n[{i}]") for i in range(intensity.size)]
    out = {}
    for i, name in enumerate(loop.output_labels):
        channel = control.ss(loop.A, loop.B[:, noise_inputs] * np.sqrt(intensity)[None, :], loop.C[i:i + 1],
                             loop.D[i:i + 1][:, noise_inputs])
        out[name] = (float(field.rms[i]), h2_norm(channel))
    return out


def hinf_closed_loop(design, U: float) -> control.StateSpace:
    """T_zw of an H-infinity design's generalized plant at its schedule speed U and its controller, by `lft`."""
    s = design.schedule.setting
    g = generalized_plant(s.design_model(U), s.layout, s.weights.sigma)
    A_k, B_k, C_k, D_k = design.schedule.designs[list(design.schedule.speeds_mps).index(U)][:4]
    P = control.ss(g.A, np.hstack([g.B1, g.B2]), np.vstack([g.C1, g.C2]),
                   np.block([[np.zeros((g.C1.shape[0], g.B1.shape[1])), g.D12], [g.D21, g.D22]]))
    # the synthesis solved the sigma-shifted problem: its controller is the returned one shifted back
    K = control.ss(A_k + s.weights.sigma * np.eye(A_k.shape[0]), B_k, C_k, D_k)
    return P.lft(K, g.B2.shape[1], g.C2.shape[0])
