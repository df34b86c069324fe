"""What the eigen-solve resolves, said with the result.

A passive train at rest cannot grow: a field of 1e30 (or a radius of 1e-30) that prints
Re s = +3e44 must come with a warning naming the field, and `onsets` must not call such a
train "stable" without one. An undamped train (real parts of 1e-16 1/s, rounding of zero)
is marginal, neither stable nor unstable.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from trainss import first_onset, modes, onsets, preset
from trainss.cli import main

EXTREME = [({"k_theta": 1e30}, "k_theta = 1e+30"), ({"c_f": 1e30}, "c_f = 1e+30"),
           ({"k_f": 1e25}, "k_f = 1e+25"), ({"radius": 1e-30}, "masses and inertias")]


@pytest.mark.parametrize("fields, named", EXTREME)
def test_an_unresolvable_spectrum_is_said_to_be_so_naming_the_field(fields, named):
    result = modes(preset("sakuma2008-table2", U=0.0, **fields))
    # the passive train at rest is stable; the computed spectrum says otherwise or cannot tell
    assert result.warning is not None and "not reliable" in result.warning and named in result.warning
    assert result.to_dict()["warning"] == result.warning


def test_an_ordinary_train_has_no_resolution_warning():
    for name in ("sakuma2008-table2", "sakuma2008-table1-air", "sakuma2008-table1-vacuum"):
        for U in (0.0, 150.0, 400.0):
            assert modes(preset(name, U=U)).warning is None
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        onsets(preset("sakuma2008-table1-air"), np.arange(0.0, 401.0, 20.0))


def test_onsets_of_an_unresolvable_train_warn_instead_of_saying_stable():
    params = preset("sakuma2008-table2", k_theta=1e30)
    with pytest.warns(RuntimeWarning, match="not reliable.*k_theta = 1e\\+30"):
        onsets(params, np.arange(0.0, 401.0, 50.0))
    with pytest.warns(RuntimeWarning, match="not reliable.*k_theta = 1e\\+30"):
        first_onset(params, np.arange(0.0, 401.0, 50.0))


def test_cli_modes_and_onset_carry_the_warning_in_text_and_json(capsys):
    assert main(["modes", "--set", "U=0", "--set", "k_theta=1e30", "--json"]) == 0
    out, err = capsys.readouterr()
    assert "k_theta" in json.loads(out)["warning"] and "trainss: warning:" in err
    assert main(["onset", "--set", "k_theta=1e30", "--speeds", "0:400:50", "--json"]) == 0
    out, err = capsys.readouterr()
    assert any("k_theta" in w for w in json.loads(out)["warnings"]) and "trainss: warning:" in err


def test_an_undamped_train_is_marginal_not_unstable_nor_stable(capsys):
    vacuum = preset("sakuma2008-table1-vacuum", U=100.0)
    result = modes(vacuum)
    assert np.abs(result.eigenvalues.real).max() < 1e-12  # undamped: rounding of zero
    assert result.stability.startswith("marginal") and result.to_dict()["stability"] == result.stability
    assert modes(preset("sakuma2008-table2")).stability.startswith("stable")
    assert modes(preset("sakuma2008-table1-air", U=400.0)).stability.startswith("unstable")
    assert main(["onset", "--preset", "sakuma2008-table1-vacuum", "--speeds", "0:200:10"]) == 0
    out = capsys.readouterr().out
    assert "marginal" in out and "stable over the whole speed range" not in out
    assert main(["modes", "--preset", "sakuma2008-table1-vacuum", "--set", "U=100"]) == 0
    assert "stability: marginal" in capsys.readouterr().out
