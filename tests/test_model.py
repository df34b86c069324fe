import math

import casadi
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings, strategies as st

from trainss import TrainParameters, preset, speed_model
from trainss.model import TERM_GROUPS, TrainMatrices, assemble, bloch_blocks, first_order, resolve_terms

N_LONG = 7
J = 3  # zero-based index of an interior car of the 7-car train


def part2_interior_rows(g, beta):
    """Part 2 Eqs. (1)-(2), typed from the paper: the y_j and alpha_j rows of M, C, K.

    Returned as dicts {(row, column offset in cars, coordinate): coefficient}.
    """
    l, mu, chi, u = g.l[0], g.mu, g.chi, g.u
    kb, keta, kth = g.k_b[0], g.k_eta[0], g.k_theta[0]
    B_sigma = (2 * mu * l / math.pi) * ((1 - g.gamma) * g.C_T - g.C_N)
    friction = g.C_N * u + g.c
    M = {("y", 0, "y"): 2 * (1 + chi * mu) * l,
         ("a", 0, "a"): 2 * l * (0.25 + l**2 / 3 * (1 + chi * mu))}
    C = {("y", 0, "y"): 2 * mu * l / math.pi * friction, ("y", 0, "a"): 2 * chi * mu * l * u,
         ("a", 0, "y"): -2 * chi * mu * l * u, ("a", 0, "a"): 2 * mu * l**3 / (3 * math.pi) * friction}
    K = {("y", 1, "y"): -keta, ("y", 0, "y"): 2 * keta + 2 * kb, ("y", -1, "y"): -keta,
         ("y", 1, "a"): keta * l, ("y", -1, "a"): -keta * l, ("y", 0, "a"): -B_sigma * u**2,
         ("a", 1, "a"): -kth + keta * l**2, ("a", -1, "a"): -kth + keta * l**2,
         ("a", 0, "a"): -2 * (-kth + keta * l**2) + 2 * beta**2 * kb * l**2 + 4 * keta * l**2 - 2 * chi * mu * l * u**2,
         ("a", -1, "y"): keta * l, ("a", 1, "y"): -keta * l}
    return M, C, K


def rows_of(matrix, j):
    idx = {"y": 0, "a": 1}
    out = {}
    for row in "ya":
        for offset in (-1, 0, 1):
            for col in "ya":
                value = matrix[2 * j + idx[row], 2 * (j + offset) + idx[col]]
                if value != 0:
                    out[(row, offset, col)] = value
    return out


def assert_rows_equal(actual, expected):
    keys = set(actual) | {k for k, v in expected.items() if v != 0}
    scale = max(abs(v) for v in expected.values())
    for key in keys:
        assert actual.get(key, 0.0) == pytest.approx(expected.get(key, 0.0), abs=1e-12 * scale, rel=1e-10), key


def nonnegative(high):
    """0 or a normal float up to ``high`` (subnormal values would test rounding, not the model)."""
    return st.one_of(st.just(0.0), st.floats(high * 1e-6, high))


trains = st.builds(
    lambda **kw: TrainParameters(n_cars=N_LONG, **kw),
    car_length=st.floats(5.0, 40.0), radius=st.floats(0.5, 3.0), rho_car=st.floats(50.0, 500.0),
    beta=nonnegative(1.0), k_b=st.floats(1e4, 1e6), k_eta=nonnegative(1e5),
    k_theta=nonnegative(1e8), rho_f=nonnegative(2.0),
    tunnel_radius_ratio=st.one_of(st.floats(1.1, 10.0), st.just(math.inf)),
    C_N=nonnegative(0.05), C_T=nonnegative(0.05),
    gamma=st.one_of(st.just(0.0), st.floats(-1.0, -1e-6), st.floats(1e-6, 1.0)),
    c_visc=nonnegative(0.1), U=nonnegative(200.0),
    f_t=nonnegative(1.0), f_n=nonnegative(1.0), C_b=nonnegative(0.3), C_D=nonnegative(0.3),
).map(lambda p: p.replace(k_f=p.k_b))


@settings(max_examples=40, deadline=None)
@given(params=trains, k0=st.floats(1e3, 1e6))
def test_interior_rows_equal_part2_eqs_1_2_and_the_bloch_blocks(params, k0):
    g = params.dimensionless(k0=k0)
    mats = assemble(params, dimensionless=g)
    expected = part2_interior_rows(g, params.beta)
    for matrix, ref in zip((mats.M, mats.C, mats.K), expected):
        assert_rows_equal(rows_of(matrix, J), ref)
    blocks = bloch_blocks(params, dimensionless=g)
    rows = slice(2 * J, 2 * J + 2)
    np.testing.assert_allclose(blocks.M, mats.M[rows, rows], rtol=1e-12, atol=0)
    np.testing.assert_allclose(blocks.C, mats.C[rows, rows], rtol=1e-12, atol=0)
    np.testing.assert_allclose(blocks.K_0, mats.K[rows, rows], rtol=1e-12, atol=1e-12 * np.abs(blocks.K_0).max())
    np.testing.assert_allclose(blocks.K_minus, mats.K[rows, 2 * J - 2:2 * J], rtol=1e-12, atol=0)
    np.testing.assert_allclose(blocks.K_plus, mats.K[rows, 2 * J + 2:2 * J + 4], rtol=1e-12, atol=0)


def test_bloch_blocks_carry_the_coupler_dampers():
    params = preset("sakuma2008-table1-air", U=100.0, c_f=2.0e4, c_b=3.0e4, c_eta=1.0e4, c_theta=5.0e5)
    mats = assemble(params.replace(n_cars=N_LONG), without="end_terms")
    blocks = bloch_blocks(params)
    rows = slice(2 * J, 2 * J + 2)
    assert blocks.has_coupled_damping and not bloch_blocks(params.replace(c_eta=0.0, c_theta=0.0)).has_coupled_damping
    np.testing.assert_allclose(blocks.C, mats.C[rows, rows], rtol=1e-12)
    np.testing.assert_allclose(blocks.C_minus, mats.C[rows, 2 * J - 2:2 * J], rtol=1e-12, atol=0)
    np.testing.assert_allclose(blocks.C_plus, mats.C[rows, 2 * J + 2:2 * J + 4], rtol=1e-12, atol=0)
    # a rigid-body translation of the whole train (k = 0) does not stretch the coupler dampers
    bare = bloch_blocks(params.replace(c_eta=0.0, c_theta=0.0))
    np.testing.assert_allclose(blocks.damping([0.0])[0, :, 0], bare.C[:, 0], rtol=1e-12)


def test_dimensionless_matrices_are_a_rescaling_of_si():
    params = preset("sakuma2008-table2", f_t=0.5, C_b=0.2)
    g = params.dimensionless(k0=1e4)
    si = _by_frequency(scipy.linalg.eigvals(*_pencil(assemble(params))))
    nd = _by_frequency(scipy.linalg.eigvals(*_pencil(assemble(params, dimensionless=g))) * g.time_scale)
    np.testing.assert_allclose(nd, si, rtol=1e-7)  # clustered eigenvalues: conditioning, not scaling


def _by_frequency(eigs):
    return eigs[np.lexsort((eigs.real, eigs.imag))]


def _pencil(mats):
    n = mats.M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-mats.K, -mats.C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), mats.M]])
    return A, B


def test_vacuum_matrices_are_symmetric_and_dampers_mirror_springs():
    p = preset("sakuma2008-table1-vacuum", n_cars=6, k_theta=3e7, k_f=(1e5, 2e5, 3e5, 4e5, 5e5, 6e5))
    mats = assemble(p)
    for m in (mats.M, mats.K):
        np.testing.assert_array_equal(m, m.T)
    damped = p.replace(k_f=0.0, k_b=0.0, k_eta=0.0, k_theta=0.0,
                       c_f=p.k_f, c_b=p.k_b, c_eta=p.k_eta, c_theta=p.k_theta)
    np.testing.assert_array_equal(assemble(damped).C, mats.K)


def test_one_car_frequencies_equal_closed_forms():
    p = preset("sakuma2008-table1-vacuum", n_cars=1)
    mats = assemble(p)
    omega = np.sqrt(np.sort(scipy.linalg.eigvalsh(mats.K, mats.M)))
    half = p.car_length / 2
    mass = p.mass_per_length * p.car_length
    inertia = mass * (p.radius**2 / 4 + half**2 / 3)
    np.testing.assert_allclose(omega, [math.sqrt(2 * p.k_b / mass),
                                       math.sqrt(2 * p.beta**2 * p.k_b * half**2 / inertia)], rtol=1e-10)


def test_air_breaks_symmetry_only_through_the_named_groups():
    p = preset("sakuma2008-table2", C_N=0.01, f_t=0.5, C_b=0.3, f_n=0.5)
    mats = assemble(p)
    assert np.abs(mats.C - mats.C.T).max() > 0 and np.abs(mats.K - mats.K.T).max() > 0
    sym = assemble(p, without=("coriolis", "friction_stiffness", "nose", "tail", "base_drag", "form_drag"))
    np.testing.assert_allclose(sym.C, sym.C.T, atol=1e-9)
    np.testing.assert_allclose(sym.K, sym.K.T, atol=1e-6)
    vacuum = assemble(p.replace(rho_f=0.0))
    no_fluid = assemble(p, without="fluid")
    for a, b in zip((vacuum.M, vacuum.C, vacuum.K), (no_fluid.M, no_fluid.C, no_fluid.K)):
        np.testing.assert_array_equal(a, b)


def test_end_terms_follow_part1_section_4_1():
    p = preset("sakuma2008-table2", f_n=0.7, f_t=0.8, C_b=0.157, C_D=0.05)
    n, half, U = p.n_cars, p.car_length / 2, p.U
    flux = p.confinement * p.fluid_mass_per_length * U
    full, bare = assemble(p), assemble(p, without="end_terms")
    dC, dK = full.C - bare.C, full.K - bare.K
    y1, a1, yN, aN = 0, 1, 2 * n - 2, 2 * n - 1
    # tail: +(1 - f_t) chi M0 U (y' + l alpha' + U alpha) on y_N and l times it on alpha_N
    tail = (1 - p.f_t) * flux
    assert dC[yN, yN] == pytest.approx(tail) and dC[yN, aN] == pytest.approx(tail * half)
    assert dC[aN, yN] == pytest.approx(tail * half) and dC[aN, aN] == pytest.approx(tail * half**2)
    base = 0.5 * p.rho_f * math.pi * p.radius**2 * U**2 * p.C_b
    assert dK[yN, aN] == pytest.approx(tail * U - base) and dK[aN, aN] == pytest.approx(tail * U * half)
    # nose: -(1 - f_n) chi M0 U (y' - l alpha' + U alpha) on y_1, +l times it on alpha_1
    nose = (1 - p.f_n) * flux
    assert dC[y1, y1] == pytest.approx(-nose) and dC[y1, a1] == pytest.approx(nose * half)
    assert dC[a1, a1] == pytest.approx(-nose * half**2)
    form = 0.5 * p.rho_f * math.pi * p.radius**2 * U**2 * p.C_D
    assert dK[y1, a1] == pytest.approx(-nose * U - form) and dK[a1, a1] == pytest.approx(nose * U * half)
    interior = np.ones(2 * n, bool)
    interior[[y1, a1, yN, aN]] = False
    assert not np.any(dC[interior]) and not np.any(dK[interior])


def test_missing_neighbour_at_the_ends():
    p = preset("sakuma2008-table1-vacuum", n_cars=4, k_theta=3e7)
    K = assemble(p).K
    half = p.car_length / 2
    assert K[0, 0] == pytest.approx(2 * p.k_b + p.k_eta)  # one coupler only
    assert K[1, 1] == pytest.approx(2 * p.beta**2 * p.k_b * half**2 + p.k_eta * half**2 + p.k_theta)
    assert K[2, 2] == pytest.approx(2 * p.k_b + 2 * p.k_eta)


def test_casadi_assembly_equals_numpy():
    rng = np.random.default_rng(1)
    p = preset("sakuma2008-table2", n_cars=4, f_t=0.8)
    c_f, c_b = casadi.SX.sym("c_f", 4), casadi.SX.sym("c_b")
    c_eta, c_theta = casadi.SX.sym("c_eta", 3), casadi.SX.sym("c_theta")
    sym = assemble(p, overrides={"c_f": c_f, "c_b": c_b, "c_eta": c_eta, "c_theta": c_theta})
    fn = casadi.Function("mck", [c_f, c_b, c_eta, c_theta], [sym.M, sym.C, sym.K])
    values = rng.uniform(0, 1e5, 4), rng.uniform(0, 1e5), rng.uniform(0, 1e4, 3), rng.uniform(0, 1e6)
    numeric = assemble(p.replace(c_f=tuple(values[0]), c_b=values[1], c_eta=tuple(values[2]), c_theta=values[3]))
    for s, ref in zip(fn(*values), (numeric.M, numeric.C, numeric.K)):
        np.testing.assert_allclose(np.array(s), ref, rtol=1e-13, atol=1e-9)


def test_first_order_form_satisfies_the_second_order_equations():
    # x = (q, q'), x' = A x + B f must give q' back and M q'' + C q' + K q = B f (an identity
    # checked on random states and inputs, with a non-diagonal M so the LU route runs too)
    rng = np.random.default_rng(3)
    p = preset("sakuma2008-table2", n_cars=3)
    mats = assemble(p)
    coupled = TrainMatrices(M=mats.M + 0.1 * np.diag(np.diag(mats.M)[1:], 1) + 0.1 * np.diag(np.diag(mats.M)[1:], -1),
                            C=mats.C, K=mats.K, B=rng.normal(size=(6, 2)), n_cars=3)
    for m in (mats, coupled, assemble(p, sparse=True)):
        A, B = first_order(m)
        M, C, K, Bq = (np.asarray(x.toarray() if hasattr(x, "toarray") else x) for x in (m.M, m.C, m.K, m.B))
        x, f = rng.normal(size=12), rng.normal(size=Bq.shape[1])
        rate = A @ x + B @ f
        np.testing.assert_array_equal(rate[:6], x[6:])
        scale = np.abs(K @ x[:6]).max() + np.abs(C @ x[6:]).max() + np.abs(Bq @ f).max()
        np.testing.assert_allclose(M @ rate[6:] + C @ x[6:] + K @ x[:6], Bq @ f, rtol=0, atol=1e-13 * scale)


@pytest.mark.parametrize("symbolic_mass", [False, True])
def test_first_order_of_casadi_matrices_is_the_numpy_form(symbolic_mass):
    rng = np.random.default_rng(4)
    p = preset("sakuma2008-table2", n_cars=3)
    c_f = casadi.SX.sym("c_f", 3)
    sym = assemble(p, overrides={"c_f": c_f})
    mass_scale = casadi.SX.sym("m")
    if symbolic_mass:  # a mass matrix that is itself a function of a symbol
        sym = TrainMatrices(M=mass_scale * sym.M, C=sym.C, K=sym.K, B=sym.B, n_cars=3)
    A, B = first_order(sym)
    assert isinstance(A, casadi.SX) and isinstance(B, casadi.SX if symbolic_mass else np.ndarray)
    # the velocity identity stays structurally sparse (a dense one fills a Kronecker-form Lyapunov solve)
    assert A[:6, 6:].sparsity().is_equal(casadi.Sparsity.diag(6))
    values = rng.uniform(1e4, 1e5, 3)
    A_num, B_num = first_order(assemble(p.replace(c_f=tuple(values))))
    evaluate = casadi.Function("ab", [c_f, mass_scale], [A, casadi.DM(B) if isinstance(B, np.ndarray) else B])
    A_sym, B_sym = (np.array(v) for v in evaluate(values, 1.0))
    np.testing.assert_allclose(A_sym, A_num, rtol=1e-13, atol=1e-13 * np.abs(A_num).max())
    np.testing.assert_allclose(B_sym, B_num, rtol=1e-13, atol=0)


def test_the_speed_model_writes_the_same_first_order_form():
    # one helper: A(U) = A0 + U A1 + U^2 A2 is the first-order form of matrices(U)
    family = speed_model(preset("sakuma2008-table1-air", n_cars=4, c_visc=0.05, C_D=0.1))
    U = 137.0
    np.testing.assert_allclose(family.state_matrix(U), first_order(family.matrices(U))[0], rtol=1e-13,
                               atol=1e-13 * np.abs(family.state_matrix(U)).max())


def test_sparse_equals_dense_and_is_block_tridiagonal():
    p = preset("sakuma2008-table2", n_cars=30, f_t=0.8)
    dense, sparse = assemble(p), assemble(p, sparse=True)
    for d, s in zip((dense.M, dense.C, dense.K), (sparse.M, sparse.C, sparse.K)):
        np.testing.assert_array_equal(s.toarray(), d)
        rows, cols = s.nonzero()
        assert np.max(np.abs(rows // 2 - cols // 2)) <= 1


def test_term_groups_and_errors():
    assert resolve_terms("fluid") == frozenset(TERM_GROUPS)
    with pytest.raises(ValueError, match="unknown term group 'corriolis'"):
        assemble(preset("sakuma2008-table2"), without=["corriolis"])
    with pytest.raises(ValueError, match="identical cars"):
        bloch_blocks(preset("sakuma2008-table2", k_f=(1.0, 2.0, 3.0, 4.0, 5.0)))
    with pytest.raises(ValueError, match="overrides take"):
        assemble(preset("sakuma2008-table2"), overrides={"U": 3.0})
