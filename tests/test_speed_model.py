"""The exact speed polynomial: C(U) = C0 + U C1, K(U) = K0 + U K1 + U^2 K2."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings, strategies as st

from trainss import TrainParameters, preset, speed_model
from trainss.model import assemble, first_order


def nonnegative(high):
    return st.one_of(st.just(0.0), st.floats(high * 1e-6, high))


trains = st.builds(
    TrainParameters,
    n_cars=st.integers(1, 6), car_length=st.floats(5.0, 40.0), radius=st.floats(0.5, 3.0),
    rho_car=st.floats(50.0, 500.0), beta=nonnegative(1.0), k_f=st.floats(1e4, 1e6), k_b=st.floats(1e4, 1e6),
    c_f=nonnegative(1e5), c_b=nonnegative(1e5), k_eta=nonnegative(1e5), c_eta=nonnegative(1e4),
    k_theta=nonnegative(1e8), c_theta=nonnegative(1e6), rho_f=nonnegative(2.0),
    tunnel_radius_ratio=st.one_of(st.floats(1.1, 10.0), st.just(math.inf)),
    C_N=nonnegative(0.05), C_T=nonnegative(0.05), gamma=st.floats(-1.0, 1.0), c_visc=nonnegative(0.1),
    f_t=nonnegative(1.0), f_n=nonnegative(1.0), C_b=nonnegative(0.3), C_D=nonnegative(0.3))


@settings(max_examples=60, deadline=None)
@given(params=trains, U=st.floats(0.0, 500.0))
def test_matrices_equal_a_fresh_assembly_at_random_parameters_and_speeds(params, U):
    family = speed_model(params)
    mats, direct = family.matrices(U), assemble(params.replace(U=U))
    for name in ("M", "C", "K", "B"):
        A, B = getattr(direct, name), getattr(mats, name)
        np.testing.assert_allclose(B, A, rtol=0, atol=1e-12 * max(1.0, np.abs(A).max()), err_msg=name)
    A = first_order(direct)[0]
    np.testing.assert_allclose(family.state_matrix(U), A, rtol=0, atol=1e-12 * np.abs(A).max())


def test_coefficients_are_the_derivatives_of_the_assembled_matrices():
    # An independent route: central differences of assemble() in U (exact for a quadratic law).
    params = preset("sakuma2008-table1-air", c_visc=0.05, f_n=0.7, f_t=0.4, C_D=0.1, C_b=0.2, gamma=0.3,
                    c_f=1e4, c_eta=2e3)
    family = speed_model(params)
    h, U = 50.0, 150.0
    lo, mid, hi = (assemble(params.replace(U=u)) for u in (U - h, U, U + h))
    scale_C, scale_K = np.abs(mid.C).max(), np.abs(mid.K).max()
    np.testing.assert_allclose(family.C1, (hi.C - lo.C) / (2 * h), atol=1e-11 * scale_C / U)
    np.testing.assert_allclose(family.K1 + 2 * U * family.K2, (hi.K - lo.K) / (2 * h), atol=1e-11 * scale_K / U)
    np.testing.assert_allclose(2 * family.K2, (hi.K - 2 * mid.K + lo.K) / h**2, atol=1e-10 * scale_K / U**2)
    np.testing.assert_array_equal(family.M, mid.M)
    # at rest only the structure and the still-air friction remain
    rest = assemble(params.replace(U=0.0))
    np.testing.assert_allclose(family.C0, rest.C, rtol=1e-14)
    np.testing.assert_allclose(family.K0, rest.K, rtol=1e-14)


def test_speed_terms_follow_the_model_term_by_term():
    params = preset("sakuma2008-table2", n_cars=3)
    # without any fluid term nothing depends on the speed
    still = speed_model(params, without="fluid")
    for name in ("C1", "K1", "K2"):
        assert not np.any(getattr(still, name)), name
    # the Coriolis pair is the skew part of C1 and is linear in U
    coriolis = speed_model(params).C1 - speed_model(params, without="coriolis").C1
    np.testing.assert_allclose(coriolis, -coriolis.T)
    chi_M0_l = params.confinement * params.fluid_mass_per_length * params.car_length / 2
    assert coriolis[0, 1] == pytest.approx(2 * chi_M0_l)


def test_batched_eigenvalues_equal_one_solve_per_speed():
    params = preset("sakuma2008-table1-air", n_cars=4)
    family = speed_model(params)
    speeds = np.linspace(0.0, 400.0, 37)
    batched = family.eigenvalues(speeds)
    for U, s in zip(speeds, batched):
        ref = scipy.linalg.eigvals(first_order(assemble(params.replace(U=U)))[0])
        scale = np.abs(ref).max()
        # the same spectrum: every reference eigenvalue has a batched partner
        gaps = np.abs(ref[:, None] - s[None, :]).min(axis=1)
        assert gaps.max() < 1e-9 * scale, U
    np.testing.assert_array_equal(family.state_matrices(speeds)[5], family.state_matrix(speeds[5]))


def test_plants_carry_the_speed_and_match_the_plant():
    from trainss import plant, plants

    params = preset("sakuma2008-table2", n_cars=2)
    family = speed_model(params, without="munk")
    for train in (family, params):  # a speed model keeps its term groups; a train takes without=
        options = {} if train is family else {"without": "munk"}
        for U, sys in zip((0.0, 102.3), plants(train, [0.0, 102.3], **options)):
            ref = plant(params.replace(U=U), without="munk")
            np.testing.assert_allclose(sys.A, ref.A, rtol=1e-12, atol=1e-12 * np.abs(ref.A).max())
            assert sys.input_labels == ref.input_labels and sys.params["U"] == U
    # without the term group the plants differ: the check above can see it
    assert not np.allclose(plants(params, [102.3])[0].A, plant(params, without="munk").A)
    # U= on a train is its speed, as params.replace(U=U)
    np.testing.assert_array_equal(plant(params, U=60.0).A, plant(params.replace(U=60.0)).A)


def test_sparse_coefficients_equal_the_dense_ones():
    params = preset("sakuma2008-table1-air", n_cars=7)
    dense, sparse = speed_model(params), speed_model(params, sparse=True)
    for name in ("M", "C0", "C1", "K0", "K1", "K2"):
        np.testing.assert_array_equal(getattr(sparse, name).toarray(), getattr(dense, name))


def test_casadi_overrides_enter_the_speed_free_coefficients_only():
    casadi = pytest.importorskip("casadi")
    params = preset("sakuma2008-table2", n_cars=2)
    c_f = casadi.SX.sym("c_f", 2)
    family = speed_model(params, overrides={"c_f": c_f})
    C = casadi.Function("C", [c_f], [family.matrices(80.0).C])(np.array([7.66e4, 7.66e4]))
    np.testing.assert_allclose(np.array(C), assemble(params.replace(U=80.0)).C, rtol=1e-13)
    with pytest.raises(TypeError, match="symbols"):
        family.eigenvalues([10.0])


@pytest.mark.parametrize("bad, match", [(-1.0, "out of range"), (math.nan, "out of range"),
                                        ("fast", "not a real number")])
def test_bad_speeds_are_refused_naming_the_argument(bad, match):
    family = speed_model(preset("sakuma2008-table2", n_cars=1))
    with pytest.raises((ValueError, TypeError), match=match):
        family.matrices(bad)
    with pytest.raises((ValueError, TypeError), match="speeds"):
        family.eigenvalues([0.0, -5.0] if bad == "fast" else [bad])


def test_speed_model_needs_train_parameters():
    with pytest.raises(TypeError, match="params"):
        speed_model("sakuma2008-table2")
