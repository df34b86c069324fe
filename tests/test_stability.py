"""Finite-train stability: closed-form limits, the infinite-train limit, energy balance, tracking."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from trainss import eigen_loci, first_onset, modes, onsets, preset, wave_loci
from trainss.model import assemble, first_order
from trainss.stability import Onset

TABLE1_AIR = preset("sakuma2008-table1-air")


def one_car_divergence_speed(p) -> float:
    """2 beta^2 k_b l*^2 = 2 chi M0 U^2 l* (support stiffness = Munk moment), k_f = k_b."""
    half = p.car_length / 2
    return p.beta * math.sqrt(p.k_b * half / (p.confinement * p.fluid_mass_per_length))


# ---- closed-form limits -----------------------------------------------------------------
@pytest.mark.parametrize("changes", [
    {},
    {"C_N": 0.00644, "gamma": 0.4},          # the static friction couples only y to alpha
    {"beta": 1.0, "tunnel_radius_ratio": 1.6},
    {"beta": 0.3, "k_b": 2.0e5, "k_f": 2.0e5, "k_eta": 0.0},
])
def test_one_car_divergence_equals_closed_form(changes):
    p = TABLE1_AIR.replace(n_cars=1, **changes)
    expected = one_car_divergence_speed(p)
    found = onsets(p, np.linspace(0.5 * expected, 2.0 * expected, 7), without="end_terms")
    assert found[0].type == "divergence"
    assert found[0].U_mps == pytest.approx(expected, rel=1e-6)
    assert found[0].f_hz == 0.0
    # the buckling shape is pure yaw: the y equation is not loaded by the support springs
    assert abs(found[0].shape[0]) < 1e-3 * abs(found[0].shape[1]) * p.car_length


def test_bisection_brackets_the_onset_to_one_ppm():
    p = TABLE1_AIR
    onset = onsets(p, np.arange(0.0, 300.0, 25.0))[0]
    eigs = lambda U: np.linalg.eigvals(first_order(assemble(p.replace(U=U)))[0])  # noqa: E731
    assert eigs(onset.U_mps * (1 - 1e-6)).real.max() <= 0
    assert eigs(onset.U_mps * (1 + 1e-6)).real.max() > 0


def test_the_first_onset_does_not_depend_on_the_grid():
    coarse = onsets(TABLE1_AIR, np.arange(0.0, 301.0, 50.0))[0]
    fine = onsets(TABLE1_AIR, np.arange(0.0, 301.0, 3.0))[0]
    assert coarse.U_mps == pytest.approx(fine.U_mps, rel=2e-6)


def test_vacuum_train_never_loses_stability():
    found = onsets(preset("sakuma2008-table1-vacuum", k_theta=3e7), np.arange(0.0, 601.0, 50.0))
    assert found == ()


# ---- the infinite-train limit -------------------------------------------------------------
def test_finite_train_approaches_infinite_divergence_at_k_pi():
    # Fig. 8's conditions (C_N = C_T, k_theta = 0), end-car terms off. The support springs give
    # every pattern at least 2 beta^2 k_b l*^2 of yaw stiffness per car, and the alternating
    # (k = pi) yaw pattern loads no coupler, so for every N the first onset is this divergence.
    speeds = np.arange(0.0, 601.0, 20.0)
    infinite = next(o for o in wave_loci(TABLE1_AIR, math.pi, speeds).onsets if o.type == "divergence")
    closed = one_car_divergence_speed(TABLE1_AIR)
    assert infinite.U_mps == pytest.approx(closed, rel=1e-6)
    errors = []
    for n in (1, 2, 4, 8, 16):
        first = onsets(TABLE1_AIR.replace(n_cars=n), speeds, without="end_terms")[0]
        assert first.type == "divergence"
        errors.append(abs(first.U_mps - infinite.U_mps) / infinite.U_mps)
        alpha = first.shape[1::2].real
        if n > 1:  # the critical yaw pattern alternates car to car, as k = pi does
            assert np.all(np.sign(alpha[1:]) == -np.sign(alpha[:-1]))
    assert max(errors) < 2e-6


@pytest.mark.parametrize("gamma, reconstruction_u", [(0.0, 65.0), (0.25, 62.5), (0.81, 52.0)])
def test_with_end_terms_the_finite_train_flutters_first(gamma, reconstruction_u):
    # Part 1: the finite train loses stability by flutter, well below the infinite train's
    # divergence; an earlier implementation of the same reconstruction gave these u_cr (k0 = 1e4,
    # printed to 2-3 digits; docs/paper-notes.md), a regression value rather than a paper value
    speeds = np.arange(0.0, 601.0, 10.0)
    first = onsets(TABLE1_AIR.replace(gamma=gamma), speeds)[0]
    u = first.U_mps / TABLE1_AIR.dimensionless(k0=1e4).velocity_scale
    assert first.type == "flutter" and first.f_hz > 0
    assert u == pytest.approx(reconstruction_u, rel=0.01)
    assert first.U_mps < one_car_divergence_speed(TABLE1_AIR)


# ---- energy per cycle ----------------------------------------------------------------------
def test_flutter_energy_balance_and_signs():
    first = onsets(TABLE1_AIR, np.arange(0.0, 300.0, 20.0))[0]
    energy = first.energy_per_cycle
    scale = sum(abs(v) for v in energy.values())
    assert scale > 0
    # at the stability boundary the energy fed per cycle equals the energy dissipated
    assert abs(sum(energy.values())) < 1e-4 * scale
    # symmetric damping only dissipates; gyroscopic and symmetric (conservative) terms do no work
    assert energy["friction_damping"] < 0
    for conservative in ("coriolis", "munk", "added_mass"):
        assert abs(energy[conservative]) < 1e-9 * scale
    # the tail's momentum-flux term (1 - f_t) is what feeds the flutter
    assert energy["tail"] > 0 and energy["tail"] == max(energy.values())


@pytest.mark.parametrize("factor", [0.97, 1.003, 1.03])
def test_growth_rate_equals_net_power_over_twice_the_energy(factor):
    # near the onset, a mode q = Re(shape e^{(sigma + i omega) t}) grows as its mechanical energy
    # E = <T + V> gains the net power of the non-conservative forces: sigma = P / (2 E), with
    # P = (sum of the per-group work per cycle) omega / (2 pi)
    from trainss.stability import _energy_per_cycle

    onset = onsets(TABLE1_AIR, np.arange(0.0, 300.0, 20.0))[0]
    train = TABLE1_AIR.replace(U=onset.U_mps * factor)
    mats = assemble(train)
    eigs, vecs = np.linalg.eig(first_order(mats)[0])
    pick = np.argmin(np.abs(eigs - onset.eigenvalue))
    s, shape = eigs[pick], vecs[:10, pick]
    power = sum(_energy_per_cycle(train, (), shape, s.imag).values()) * s.imag / (2 * math.pi)
    stiffness = 0.5 * (mats.K + mats.K.T)
    energy = 0.25 * (s.imag**2 * np.real(shape.conj() @ mats.M @ shape)
                     + np.real(shape.conj() @ stiffness @ shape))
    assert power / (2 * energy) == pytest.approx(s.real, rel=1e-3)
    assert np.sign(s.real) == np.sign(factor - 1)


def test_flutter_mode_is_a_neutral_oscillation():
    first = onsets(TABLE1_AIR, np.arange(0.0, 300.0, 20.0))[0]
    mats = assemble(TABLE1_AIR.replace(U=first.U_mps))
    omega = 2 * math.pi * first.f_hz
    Z = mats.K - omega**2 * mats.M + 1j * omega * mats.C
    residual = np.linalg.norm(Z @ first.shape) / (np.linalg.norm(mats.K) * np.linalg.norm(first.shape))
    assert residual < 1e-6
    assert abs(first.eigenvalue.real) < 1e-6 * abs(first.eigenvalue)


def test_divergence_energy_is_static_and_balanced():
    p = TABLE1_AIR.replace(n_cars=3)
    found = onsets(p, np.arange(300.0, 400.0, 5.0), without="end_terms")[0]
    assert found.type == "divergence"
    energy = found.energy_per_cycle
    assert energy["munk"] > 0 and energy["structure"] < 0  # the Munk moment undoes the springs
    assert abs(sum(energy.values())) < 1e-4 * energy["munk"]


def test_damper_support_raises_the_flutter_speed():
    undamped = onsets(TABLE1_AIR, np.arange(0.0, 600.0, 10.0))[0]
    damped_train = TABLE1_AIR.replace(c_f=2e3, c_b=2e3)
    damped = onsets(damped_train, np.arange(0.0, 600.0, 10.0))
    assert undamped.type == "flutter"
    assert damped, "the damped train too loses stability below 600 m/s (it diverges)"
    assert damped[0].U_mps > undamped.U_mps
    # the dampers remove the flutter below the divergence, which no damper moves: at a divergence
    # det K(U) = 0 (a static loss of stiffness), checked here on K alone, without the eigen-solver
    assert damped[0].type == "divergence"
    det_sign = lambda U: np.linalg.slogdet(assemble(damped_train.replace(U=U)).K)[0]  # noqa: E731
    assert det_sign(damped[0].U_mps * (1 - 1e-5)) == -det_sign(damped[0].U_mps * (1 + 1e-5))


# ---- loci ----------------------------------------------------------------------------------
def test_loci_match_modes_and_come_in_conjugate_pairs():
    p = preset("sakuma2008-table2", n_cars=3)
    loci = eigen_loci(p, [50.0, 102.3])
    reference = modes(p).eigenvalues
    last = loci.eigenvalues[-1]
    for s in reference:
        assert np.min(np.abs(last - s)) < 1e-9 * np.abs(s)
        assert np.min(np.abs(last - s.conjugate())) < 1e-9 * np.abs(s)


def test_mac_tracking_keeps_a_mode_through_a_frequency_crossing():
    # one car with k_f = k_b: lateral and yaw motions are uncoupled; the yaw frequency rises
    # with beta through the lateral one. Sorting by frequency would swap them at the crossing.
    p = preset("sakuma2008-table1-vacuum", n_cars=1)
    betas = np.linspace(0.2, 1.0, 17)
    loci = eigen_loci(p, parameter="beta", values=betas)
    half = p.car_length / 2
    yaw_columns = [m for m in range(4) if abs(loci.shapes[0, m, 1]) * half > abs(loci.shapes[0, m, 0])]
    assert len(yaw_columns) == 2
    for m in yaw_columns:
        shapes = loci.shapes[:, m]
        assert np.all(np.abs(shapes[:, 1]) * half > 100 * np.abs(shapes[:, 0]))  # still yaw
        assert np.all(np.diff(loci.f_hz[:, m]) > 0)  # and still rising
    expected = np.sqrt(2 * p.k_b * (betas * half) ** 2
                       / (p.car_mass * (p.radius**2 / 4 + half**2 / 3))) / (2 * np.pi)
    np.testing.assert_allclose(loci.f_hz[:, yaw_columns[0]], expected, rtol=1e-9)


def test_speed_loci_do_not_depend_on_the_grid_through_the_flutter():
    # tracking is grid-independent: a coarse grid follows the same branches as a fine one
    fine = np.arange(150.0, 300.0, 0.5)
    train = TABLE1_AIR.replace(n_cars=2)
    loci_fine = eigen_loci(train, fine)
    loci_coarse = eigen_loci(train, fine[::6])
    np.testing.assert_allclose(loci_coarse.eigenvalues, loci_fine.eigenvalues[::6], rtol=0, atol=1e-12)
    stable = loci_fine.stable
    assert stable[0] and not stable.all()
    # the branch that goes unstable moves continuously: its growth rate changes by little per step
    worst = np.argmax(loci_fine.eigenvalues[-1].real)
    assert np.abs(np.diff(loci_fine.eigenvalues[:, worst])).max() < 0.01


def test_loci_views():
    loci = eigen_loci(TABLE1_AIR.replace(n_cars=2), np.linspace(0.0, 300.0, 7))
    ds = loci.to_xarray()
    assert ds["eigenvalue_real"].dims == ("U", "mode") and ds["eigenvalue_imag"].shape == (7, 8)
    cplt = loci.plot()
    assert len(cplt.lines[0, 0]) >= 8
    cplt = loci.root_locus()
    assert cplt.axes.shape == (1, 1)


# ---- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    (dict(parameter="k_spring", values=[1.0, 2.0]), "k_spring"),
    (dict(parameter="beta", values=[0.5, 0.4, 0.6]), "monotonic"),
    (dict(parameter="beta", values=[]), "non-empty"),
    (dict(parameter="beta", values=[0.5, 1.5]), "beta"),
    (dict(parameter="n_cars", values=[1, 2]), "n_cars"),
    (dict(speeds=[0.0, 10.0], values=[1.0]), "not both"),
])
def test_eigen_loci_rejects_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        eigen_loci(TABLE1_AIR, **kwargs)


@pytest.mark.parametrize("speeds, match", [
    ([10.0], "at least 2"),
    ([0.0, 20.0, 10.0], "monotonic"),
    ([-5.0, 10.0], r"speed_range\[0\] = -5.0 is out of range; allowed range \[0, inf\) m/s"),
    ([0.0, math.nan], "not finite"),
])
def test_onsets_rejects_bad_speeds(speeds, match):
    with pytest.raises(ValueError, match=match):
        onsets(TABLE1_AIR, speeds)


def test_onsets_rejects_unknown_term_group():
    with pytest.raises(ValueError, match="unknown term group"):
        onsets(TABLE1_AIR, [0.0, 10.0], without="tail_fin")


def test_onset_to_dict_is_json_ready():
    onset = Onset("divergence", 355.0, 0.0, 0.1 + 0j, np.zeros(2, complex))
    assert onset.to_dict() == {"type": "divergence", "U_mps": 355.0, "f_hz": 0.0}


# ---- command line ---------------------------------------------------------------------------
def test_cli_onset_json_matches_the_api(capsys):
    import json

    from trainss.cli import main

    status = main(["onset", "--preset", "sakuma2008-table1-air", "--speeds", "0:300:10", "--json"])
    out = capsys.readouterr().out
    assert status == 0
    rows = json.loads(out)["onsets"]
    api = onsets(TABLE1_AIR, np.arange(0.0, 301.0, 10.0))
    assert [r["type"] for r in rows] == [o.type for o in api]
    np.testing.assert_allclose([r["U_mps"] for r in rows], [o.U_mps for o in api], rtol=1e-12)
    assert [r["U_mps"] for r in rows] == sorted(r["U_mps"] for r in rows)
    assert set(rows[0]) == {"type", "U_mps", "f_hz"}


def test_cli_onset_without_end_terms_and_text_output(capsys):
    from trainss.cli import main

    status = main(["onset", "--preset", "sakuma2008-table1-air", "--set", "n_cars=1", "--speeds", "300:400:50",
                   "--without", "end_terms"])
    out = capsys.readouterr().out
    assert status == 0 and out.startswith("divergence") and "munk" in out
    assert f"{one_car_divergence_speed(TABLE1_AIR):.4f}"[:6] in out


@pytest.mark.parametrize("args, fragment", [
    (["--speeds", "10:0:1"], "STOP >= START"),
    (["--speeds", "abc"], "START:STOP:STEP"),
    (["--set", "k_theta=-1"], "k_theta"),
])
def test_cli_onset_bad_input_exits_2_with_one_line(capsys, args, fragment):
    from trainss.cli import main

    status = main(["onset", "--preset", "sakuma2008-table1-air", *args])
    err = capsys.readouterr().err
    assert status == 2 and fragment in err and err.count("\n") == 1


# ---- a train already unstable where the range starts -------------------------------------------
def test_a_train_unstable_at_the_range_start_says_so():
    # three flutter pairs are already growing at 250 m/s (onsets at 223.9 and 241.5 m/s)
    speeds = np.arange(250.0, 301.0, 10.0)
    found = onsets(TABLE1_AIR, speeds)
    eigs = np.linalg.eigvals(first_order(assemble(TABLE1_AIR.replace(U=250.0)))[0])
    fastest = eigs[np.argmax(eigs.real)]
    assert fastest.real > 1e-3  # an independent solve: it really grows at 250 m/s
    assert found and found[0].type == "unstable"
    assert found[0].U_mps == 250.0
    assert found[0].eigenvalue.real == pytest.approx(fastest.real, rel=1e-9)
    assert found[0].f_hz == pytest.approx(abs(fastest.imag) / (2 * math.pi), rel=1e-9)
    assert found[0].to_dict()["type"] == "unstable"
    # the map's code for the same train and range
    from trainss import stability_map
    from trainss.sweep import ONSET_CODES

    ds = stability_map(TABLE1_AIR, {"C_N": [TABLE1_AIR.C_N]}, speeds=speeds, scheduler="serial",
                       progress=False)
    assert int(ds["onset_type"][0]) == ONSET_CODES["unstable"]
    assert float(ds["critical_speed"][0]) == 250.0
    assert float(ds["critical_f_hz"][0]) == pytest.approx(found[0].f_hz, rel=1e-9)


def test_cli_onset_says_unstable_at_the_start(capsys):
    import json

    from trainss.cli import main

    assert main(["onset", "--preset", "sakuma2008-table1-air", "--speeds", "250:300:10"]) == 0
    text = capsys.readouterr().out
    assert "stable over the whole speed range" not in text
    assert text.startswith("unstable") and "250" in text
    assert main(["onset", "--preset", "sakuma2008-table1-air", "--speeds", "250:300:10", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["unstable_at_start"] is True
    assert doc["onsets"][0]["type"] == "unstable" and doc["onsets"][0]["U_mps"] == 250.0
    assert main(["onset", "--preset", "sakuma2008-table1-air", "--speeds", "0:200:50", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["onsets"] == [] and doc["unstable_at_start"] is False and doc["warnings"] == []
    # no onset, but at rest the train without dampers is undamped: marginal, not stable
    ends = doc["stability_at_range_ends"]
    assert [end["U_mps"] for end in ends] == [0.0, 200.0]
    assert ends[0]["stability"].startswith("marginal") and ends[1]["stability"].startswith("stable")


# ---- one instability tolerance ---------------------------------------------------------------
def test_unsupported_train_onsets_and_map_agree():
    # Without support springs the train at rest has rigid-body modes: double zero eigenvalues,
    # computed only to sqrt(eps) (about 1e-8 1/s here). They neither grow nor decay, so the
    # train at U = 0 is not unstable; at any U > 0 the Munk moment, with no spring against it,
    # makes a real eigenvalue grow in proportion to U: divergence from U = 0 on. Both routes
    # locate crossings within the rounding of det K near U = 0 (1e-6 and 5e-5 m/s, machine
    # dependent); both report the onset at the first speed, exactly.
    from trainss import stability_map
    from trainss.sweep import ONSET_CODES

    p = TABLE1_AIR.replace(n_cars=3, k_f=0.0, k_b=0.0)
    speeds = np.arange(0.0, 401.0, 10.0)
    eigs = np.linalg.eigvals(first_order(assemble(p.replace(U=1.0)))[0])
    assert eigs.real.max() > 1e-3 and abs(eigs[np.argmax(eigs.real)].imag) == 0.0
    first = onsets(p, speeds)[0]
    assert first.type == "divergence" and first.f_hz == 0.0
    assert first.U_mps == 0.0
    ds = stability_map(p, {"C_N": [p.C_N, 2 * p.C_N]}, speeds=speeds, scheduler="serial", progress=False)
    assert ds["onset_type"].values.tolist() == [ONSET_CODES["divergence"]] * 2
    assert ds["critical_speed"].values.tolist() == [0.0, 0.0]  # the second column is continued
    assert first_onset(p, speeds).U_mps == 0.0
    # with supports the same train's onset is well away from the first speed, and is not moved
    supported = onsets(p.replace(k_f=3.53e5, k_b=3.53e5), speeds)
    assert not supported or supported[0].U_mps > 1.0
