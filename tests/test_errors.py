"""The error policy: bad input is an InputError naming the argument; anything else is a bug.

Wrong types give errors that name the argument (never an
AttributeError from deep inside), and the command line maps only explicit validation to exit
status 2, so programming errors keep their traceback.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import trainss
from trainss import InputError, InputTypeError, RunError, TrainParameters, TravellingForce, preset
from trainss.cli import main

PACKAGE = Path(trainss.__file__).parent
TRAIN = preset("sakuma2008-table2", n_cars=2)
FORCE = TravellingForce(wavelength=30.0)


@pytest.mark.slow
def test_every_explicit_validation_raises_an_input_error():
    # `raise ValueError(...)` / `raise TypeError(...)` in the package would be read by the command line
    # as an internal error (a traceback, exit 1) instead of bad input (one line, exit 2)
    replacement = {"ValueError": "InputError", "TypeError": "InputTypeError"}
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call) \
                    and isinstance(node.exc.func, ast.Name) and node.exc.func.id in replacement:
                builtin = node.exc.func.id
                found.append(f"trainss/{path.relative_to(PACKAGE)}:{node.lineno}: write `raise "
                             f"{replacement[builtin]}(...)` instead of `raise {builtin}(...)`")
    assert not found, ("validations must raise trainss.errors.InputError (a ValueError) or InputTypeError (also a "
                       "TypeError), imported with `from .errors import InputError, InputTypeError` (`from ..errors` "
                       "in trainss/cli/), and doctests then show `trainss.errors.InputError: ...`:\n"
                       + "\n".join(found))


def test_input_errors_are_value_and_type_errors():
    assert issubclass(InputError, ValueError) and issubclass(InputTypeError, TypeError)
    assert issubclass(InputTypeError, InputError) and not issubclass(RunError, InputError)


# ---- the Python API: wrong types name the argument ------------------------------------------
@pytest.mark.parametrize("call, name", [
    (lambda: trainss.plant("x"), "params"),
    (lambda: trainss.modes(None), "params"),
    (lambda: trainss.steady_state(TRAIN, None), "force"),
    (lambda: trainss.steady_state("sakuma2008-table2", FORCE), "params"),
    (lambda: trainss.stability_map("x", {"U": [0.0, 10.0]}, progress=False), "params"),
    (lambda: TRAIN.dimensionless(k0="1"), "k0"),
    (lambda: trainss.modes(TRAIN, without=5), "without"),
    (lambda: trainss.stability_map(TRAIN, {"C_N": "abc"}, scheduler="serial", progress=False), "C_N"),
    (lambda: trainss.stability_map(TRAIN, {"U": [0.0, 10.0]}, out=5, scheduler="serial", progress=False), "out"),
    (lambda: trainss.bands(42), "params"),
    (lambda: trainss.dispersion(None, [0.0]), "params"),
    (lambda: trainss.wave_loci("x", 1.0, [0.0, 10.0]), "params"),
    (lambda: trainss.onsets(None, [0.0, 10.0]), "params"),
    (lambda: trainss.resonance_sweep(TRAIN, "force", [10.0, 20.0]), "force"),
    (lambda: trainss.generalized_forces(TRAIN, 30.0), "force"),
    (lambda: trainss.resonance_speeds({}, [30.0]), "params"),
    (lambda: trainss.design_dampers("x", FORCE, ["c_f"]), "params"),
])
def test_wrong_types_raise_errors_naming_the_argument(call, name):
    with pytest.raises((TypeError, ValueError)) as info:
        call()
    assert isinstance(info.value, InputError)
    assert str(info.value).startswith(f"{name} ") or f"[{name!r}]" in str(info.value)


def test_every_public_function_taking_a_train_checks_its_type():
    import importlib
    import inspect

    checked = []
    for module in ("model", "statespace", "stability", "waves", "forcing", "response", "sweep", "design", "buffeting",
                   "active", "norms", "comfort", "ride", "track"):
        module = importlib.import_module(f"trainss.{module}")
        for name in module.__all__:
            function = getattr(module, name)
            if not inspect.isfunction(function):
                continue
            parameters = list(inspect.signature(function).parameters.values())
            if not parameters or parameters[0].name != "params":
                continue
            required = [p for p in parameters[1:] if p.default is p.empty
                        and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
            with pytest.raises(InputTypeError, match=r"^params = 'x' is not a TrainParameters"):
                function("x", *([None] * len(required)))
            checked.append(name)
    assert len(checked) >= 20, checked


# ---- TOML -----------------------------------------------------------------------------------
@pytest.mark.parametrize("text, fragment", [
    ("U = 10.0\n[train]\nn_cars = 3\n", "['U']"),
    ("[train]\nn_cars = 3\n[trian]\nU = 10.0\n", "['trian']"),
    ("[trian]\nU = 10.0\n", "unknown parameter(s) ['trian']"),
    ("train = 3\n", "train = 3 is not a table"),
])
def test_toml_never_ignores_keys(text, fragment):
    with pytest.raises(InputError) as info:
        TrainParameters.from_toml(text=text)
    assert fragment in str(info.value)


def test_toml_train_table_alone_is_read():
    assert TrainParameters.from_toml(text="[train]\nn_cars = 3\nU = 10.0\n") == TrainParameters(n_cars=3, U=10.0)


# ---- the command line: bad input is 2, a bug is a traceback ---------------------------------------
def test_cli_programming_errors_keep_their_traceback(monkeypatch, capsys):
    import trainss.cli.modes as command

    for error in (TypeError("unsupported operand"), KeyError("f_hz"), ValueError("operands could not be broadcast")):
        def broken(*args, error=error, **kwargs):
            raise error

        monkeypatch.setattr(command, "modes", broken)
        with pytest.raises(type(error)):
            main(["modes", "--preset", "sakuma2008-table2"])


def test_cli_run_errors_are_one_line_and_status_1(monkeypatch, capsys):
    import trainss.cli.modes as command

    def lost(*args, **kwargs):
        raise RunError("lost the connection to the Dask scheduler tcp://x:1; run again with --resume")

    monkeypatch.setattr(command, "modes", lost)
    assert main(["modes"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "lost the connection" in err


@pytest.mark.parametrize("args, fragment", [
    (["modes", "--set", "k0=1"], "unknown parameter"),
    (["modes", "--set", "n_cars=abc"], "n_cars = 'abc' is not an integer"),
    (["bands", "--set", "car_length=1,2"], "car_length has 2 values"),
    (["loci", "--k", "9", "--speeds", "0:10:5"], "= 9.0 is out of range"),
    (["response", "--wavelength", "-3"], "wavelength = -3.0 is out of range"),
    (["onset", "--speeds", "0:10:5", "--without", "nose", "--set", "U=-1"], "U = -1"),
])
def test_cli_validation_is_status_2_and_one_line(capsys, args, fragment):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_design_dampers_against_a_zero_force_is_bad_input_not_a_division_by_zero(capsys):
    # in vacuum F_E = C_E rho_f a U^2/2 = 0, and verification divided by the zero peak
    status = main(["design-dampers", "--preset", "sakuma2008-table1-vacuum", "--vars", "c_f", "--budget", "none",
                   "--starts", "1"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and ("U = 0" in err or "rho_f = 0" in err), err
    with pytest.raises(InputError, match=r"the travelling force is zero .* rho_f = 0 kg/m\^3, U = 0 m/s"):
        trainss.design_dampers(preset("sakuma2008-table1-vacuum"), None, ["c_f"], budget=None, starts=1)
