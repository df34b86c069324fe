import math

import numpy as np
import pytest

from trainss import TrainParameters, paper_k0, preset, presets


@pytest.mark.parametrize("changes, field, fragment", [
    ({"k_b": math.nan}, "k_b", "not finite"),
    ({"radius": math.inf}, "radius", "not finite"),
    ({"n_cars": 0}, "n_cars", ">= 1"),
    ({"n_cars": 2.5}, "n_cars", "integer"),
    ({"n_cars": True}, "n_cars", "integer"),
    ({"car_length": 0.0}, "car_length", "[1e-30, 1e+30]"),
    ({"radius": -1.0}, "radius", "[1e-30, 1e+30]"),
    ({"rho_car": 0.0}, "rho_car", "[1e-30, 1e+30]"),
    ({"rho_f": -1.23}, "rho_f", "[0, 1e+30]"),
    ({"beta": 1.5}, "beta", "[0, 1]"),
    ({"beta": -0.1}, "beta", "[0, 1]"),
    ({"k_eta": -1.0}, "k_eta", "[0, 1e+30]"),
    ({"k_theta": -3e7}, "k_theta", "[0, 1e+30]"),
    ({"c_f": -1.0}, "c_f", "[0, 1e+30]"),
    ({"c_theta": -1.0}, "c_theta", "[0, 1e+30]"),
    ({"tunnel_radius_ratio": 1.0}, "tunnel_radius_ratio", "(1, 1e+30] (inf allowed)"),
    ({"tunnel_radius_ratio": 0.5}, "tunnel_radius_ratio", "(1, 1e+30] (inf allowed)"),
    ({"f_n": 1.2}, "f_n", "[0, 1]"),
    ({"f_t": -0.1}, "f_t", "[0, 1]"),
    ({"U": -5.0}, "U", "[0, 1e+30]"),
    ({"C_N": "big"}, "C_N", "not a number"),
])
def test_each_validation_rule_names_field_value_and_range(changes, field, fragment):
    with pytest.raises(ValueError) as info:
        TrainParameters(**changes)
    message = str(info.value)
    assert message.startswith(field)
    assert repr(next(iter(changes.values()))) in message or "nan" in message
    assert fragment in message


def test_per_car_tuple_needs_one_value_per_car_or_joint():
    with pytest.raises(ValueError, match="k_f has 2 values; expected one number or 3 values"):
        TrainParameters(n_cars=3, k_f=(1.0, 2.0))
    with pytest.raises(ValueError, match="k_eta has 3 values; expected one number or 2 values"):
        TrainParameters(n_cars=3, k_eta=(1.0, 2.0, 3.0))
    p = TrainParameters(n_cars=3, k_f=(1.0, 2.0, 3.0), k_eta=(4.0, 4.0))
    assert p.per_car("k_f").tolist() == [1.0, 2.0, 3.0]
    assert p.k_eta == 4.0  # identical values collapse to the uniform form
    assert not p.is_uniform and p.replace(k_f=2.0).is_uniform


def test_replace_revalidates_and_rejects_unknown_fields():
    p = TrainParameters()
    assert p.replace(U=10.0).U == 10.0 and p.U == 0.0
    with pytest.raises(ValueError, match="beta"):
        p.replace(beta=2.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        p.replace(speed=3.0)


def test_toml_round_trip_keeps_infinity_tuples_and_ints(tmp_path):
    p = preset("sakuma2008-table1-vacuum", n_cars=3, k_f=(1e5, 2e5, 3e5))
    path = tmp_path / "train.toml"
    p.to_toml(path)
    assert TrainParameters.from_toml(path) == p
    assert math.isinf(TrainParameters.from_toml(path).tunnel_radius_ratio)
    assert not list(tmp_path.glob("*.partial"))
    changed = TrainParameters.from_toml(text="U = 20.0\nn_cars = 3\n", base=p)
    assert changed == p.replace(U=20.0)
    with pytest.raises(ValueError, match="invalid TOML"):
        TrainParameters.from_toml(text="U = = 3")


def test_presets_list_and_unknown_name_lists_valid_ones():
    names = presets()
    assert set(names) == {"sakuma2008-table1-vacuum", "sakuma2008-table1-air",
                          "sakuma2008-table2", "sakuma2008-table3", "hs-bogie"}
    assert all(isinstance(text, str) and text for text in names.values())
    with pytest.raises(ValueError) as info:
        preset("shinkansen")
    for name in names:
        assert name in str(info.value)


def test_table_values():
    t2 = preset("sakuma2008-table2")
    assert (t2.n_cars, t2.beta, t2.k_theta, t2.c_f, t2.U) == (5, 0.72, 3.0e7, 7.66e4, 102.3)
    t3 = preset("sakuma2008-table3")
    assert t3.c_f == t3.c_b == 0.0 and t3.C_N == 0.00644 and t3.C_T == 0.01288
    air = preset("sakuma2008-table1-air")
    assert (air.tunnel_radius_ratio, air.rho_f, air.C_N, air.C_T, air.k_theta, air.U) \
        == (2.24, 1.23, 0.01288, 0.01288, 0.0, 0.0)
    vac = preset("sakuma2008-table1-vacuum")
    assert vac.rho_f == 0.0 and math.isinf(vac.tunnel_radius_ratio) and vac.c_f == vac.c_eta == 0.0
    assert paper_k0("sakuma2008-table2") == t2.k_b and paper_k0("sakuma2008-table3") == 1.0e4


def test_dimensionless_groups_match_the_tables():
    # Table 2: "U = 5.0 (= 102.3 m/s)" with k0 = k_b; 2l = 14.12; A/A_d = 0.2 <-> R*/a = 2.24
    g = preset("sakuma2008-table2").dimensionless()
    assert g.u == pytest.approx(5.0, rel=5e-4)
    assert 2 * g.l[0] == pytest.approx(14.12, abs=0.005)
    assert g.mu == pytest.approx(1.23 / 151.6, rel=1e-12)
    assert g.chi == pytest.approx((2.24**2 + 1) / (2.24**2 - 1), rel=1e-12)
    # the blockage A/A_d = (a/R*)^2 = 0.2 gives chi = (1 + 0.2)/(1 - 0.2) = 1.5; the table's R*/a = 2.24
    # is rounded to 3 digits (2.235..2.245 spans chi = 1.4951..1.5009), so they agree to 3.5e-3
    assert g.chi == pytest.approx((1 + 0.2) / (1 - 0.2), rel=3.5e-3)
    assert g.k_b[0] == 1.0 and g.k_theta[0] == pytest.approx(3.0e7 / (3.53e5 * 1.77**2))
    # Section 2 scales (k0 = 1e4): V0 = sqrt(k0 a / m0)
    s2 = preset("sakuma2008-table1-air").dimensionless(k0=1.0e4)
    assert s2.velocity_scale == pytest.approx(math.sqrt(1e4 * 1.77 / (151.6 * math.pi * 1.77**2)))
    assert s2.k_b[0] == pytest.approx(35.3)
    with pytest.raises(ValueError, match=r"k0 = -1.0 is out of range; allowed range \[1e-30, 1e\+30\] N/m"):
        preset("sakuma2008-table2").dimensionless(k0=-1.0)
    with pytest.raises(ValueError, match="k0 must be given"):
        preset("sakuma2008-table2", k_f=0.0, k_b=0.0).dimensionless()


def test_still_air_damping_is_referred_to_k_b():
    p = preset("sakuma2008-table1-air", c_visc=0.02)
    assert p.dimensionless().c == pytest.approx(0.02)
    # on other reference scales the same physical damping has c scaled by V0(k_b)/V0(k0)
    assert p.dimensionless(k0=1e4).c == pytest.approx(0.02 * math.sqrt(3.53e5 / 1e4))
    assert np.isfinite(p.still_air_velocity())
