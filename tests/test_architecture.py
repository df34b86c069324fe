"""The package's rooms (docs/architecture.md): no private names across modules, layers respected, one home a job.

The checks read the source (its AST), so they see imports inside functions too: an import of a
trainss module goes down the layer table wherever it stands, and none stands inside a function
(only heavy optional third-party packages are imported there). A room is a top-level module or
package (``trainss.buffeting.grids`` is in ``buffeting``); the modules of a package import each
other without a circle.
"""

from __future__ import annotations

import ast
import functools
import graphlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[1] / "trainss"
# every check walks the same modules' sources: each is parsed once
_parse = functools.lru_cache(maxsize=None)(ast.parse)

# docs/architecture.md, bottom to top: a module imports (anywhere in it) only from lower rows.
# "trainss" is the package root (its __init__ re-exports the public API of the rows below it).
LAYERS = (
    ("errors",),
    ("_checks", "_validity", "_processes", "_threads", "_limits", "_checkpoints", "_integrals"),
    ("comfort",),
    ("plots",),
    ("parameters",),
    ("parameter_sets", "_arguments"),
    ("model",),
    ("forcing", "track"),
    ("statespace", "solvers", "_branches"),
    ("_critical",),
    ("waves", "stability", "norms"),
    ("response",),
    ("buffeting",),
    ("lti", "ride"),
    ("design", "sweep", "active"),
    ("trainss",),
    ("harness",),
    ("cli",),
)
RANK = {name: rank for rank, row in enumerate(LAYERS) for name in row}


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _target(module: str, node: ast.ImportFrom) -> str:
    """The absolute module an ``from ... import`` in ``module`` reads from."""
    if not node.level:
        return node.module or ""
    base = module.split(".")[:-node.level]
    return ".".join(base + ([node.module] if node.module else []))


def private_imports(module: str, source: str) -> list[str]:
    """Every private name that ``module`` imports from another trainss module.

    ``from .x import _y`` and ``from trainss.x import _y`` count, and so does
    ``x._y`` where ``x`` is a trainss module imported by name; the module's own
    names and private modules (``from . import _checks``, ``from ._checks
    import real_scalar``) do not.
    """
    found, modules = [], {}
    for node in ast.walk(_parse(source)):
        if isinstance(node, ast.ImportFrom):
            target = _target(module, node)
            if not target.startswith("trainss"):
                continue
            for alias in node.names:
                if node.level and not node.module:  # from . import waves
                    modules[alias.asname or alias.name] = f"{target}.{alias.name}"
                if _is_private(alias.name) and target != module and not _module_exists(f"{target}.{alias.name}"):
                    found.append(f"line {node.lineno}: from {target} import {alias.name}")
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("trainss.") and alias.asname:
                    modules[alias.asname] = alias.name
    found.extend(f"line {node.lineno}: {modules[node.value.id]}.{node.attr}" for node in ast.walk(_parse(source))
                 if isinstance(node, ast.Attribute) and _is_private(node.attr) and isinstance(node.value, ast.Name)
                 and node.value.id in modules and modules[node.value.id] != module)
    return found


def _module_exists(name: str) -> bool:
    parts = name.split(".")[1:]
    path = PACKAGE.joinpath(*parts)
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


def trainss_imports(module: str, source: str) -> list[tuple[int, str, bool]]:
    """(line, trainss module, at module level) of every import of a trainss module, anywhere.

    ``from .x import y``, ``from trainss.x import y``, ``from . import x`` (the module ``x``
    when it is one, else the package) and ``import trainss.x`` count, at module level or
    inside a function or class.
    """
    tree = _parse(source)
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = _target(module, node)
            if not target.startswith("trainss"):
                continue
            if not node.module:  # from . import x, y: the modules x and y where they are modules
                named = [f"{target}.{alias.name}" for alias in node.names if _module_exists(f"{target}.{alias.name}")]
                found += [(node.lineno, name, id(node) in top) for name in named or [target]]
            else:
                found.append((node.lineno, target, id(node) in top))
        elif isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, id(node) in top) for alias in node.names
                      if alias.name == "trainss" or alias.name.startswith("trainss.")]
    return sorted(found)


def module_level_imports(module: str, source: str) -> list[tuple[int, str]]:
    """(line, trainss module) of every import at module level (not inside a function or class)."""
    return [(line, target) for line, target, top in trainss_imports(module, source) if top]


def upward_imports(module: str, source: str) -> list[str]:
    """Every import in ``module``, at module level or inside a function, that does not go down."""
    room = _room(module)
    found = []
    for line, target, top in trainss_imports(module, source):
        other = _room(target)
        if other == room:
            continue
        where = "" if top else " (inside a function)"
        if other not in RANK:
            found.append(f"line {line}{where}: {target} is not in the layer table")
        elif RANK[other] >= RANK[room]:
            found.append(f"line {line}{where}: {target} is not below {module}")
    return found


def _modules() -> dict[str, str]:
    return {".".join(("trainss",) + path.relative_to(PACKAGE).with_suffix("").parts): path.read_text()
            for path in sorted(PACKAGE.rglob("*.py"))}


def _room(module: str) -> str:
    """The row name of a module: its name, its subpackage's (``cli``, ``harness``), ``trainss`` for the root."""
    parts = module.split(".")
    if parts[1:] in ([], ["__init__"]):
        return "trainss"
    return parts[1]


MODULES = _modules()


@pytest.mark.parametrize("module", list(MODULES))
def test_no_module_imports_another_modules_private_names(module):
    assert private_imports(module, MODULES[module]) == []


@pytest.mark.parametrize("module", [m for m in MODULES if m != "trainss.__init__"])
def test_imports_only_reach_down(module):
    assert _room(module) in RANK, (f"{module} is not in the layer table (tests/test_architecture.py, "
                                   "docs/architecture.md)")
    assert upward_imports(module, MODULES[module]) == []


def test_the_layer_table_is_the_documented_one():
    text = (Path(__file__).parents[1] / "docs" / "architecture.md").read_text()
    for row in LAYERS:
        for name in row:
            assert f"`{name}`" in text, f"docs/architecture.md does not place `{name}`"


def test_the_checks_find_what_they_forbid():
    bad = '''
from .stability import _eigensystem, modes
from trainss.forcing import _check_car
from . import waves
import trainss.sweep as sweep
from ._checks import real_scalar
from . import _checks

def f():
    from .waves import _cells_at
    return waves._follow, sweep._column_result, _checks.real_scalar
'''
    assert private_imports("trainss.response", bad) == [
        "line 2: from trainss.stability import _eigensystem",
        "line 3: from trainss.forcing import _check_car",
        "line 10: from trainss.waves import _cells_at",
        "line 11: trainss.waves._follow",
        "line 11: trainss.sweep._column_result",
    ]
    assert private_imports("trainss.waves", "from .waves import _cells_at\nfrom . import _branches\n") == []
    source = "from .statespace import plant\ndef f():\n    from .plots import x\n"
    assert module_level_imports("trainss.model", source) == [(1, "trainss.statespace")]
    # a sub-package's modules sit in its row, and their relative imports resolve from the package
    assert _room("trainss.design.problem") == _room("trainss.design.__init__") == "design"
    assert _room("trainss.__init__") == "trainss"
    assert module_level_imports("trainss.design.problem", "from ..errors import InputError\nfrom .band import x\n") \
        == [(1, "trainss.errors"), (2, "trainss.design.band")]
    assert module_level_imports("trainss.design.__init__", "from .problem import DamperProblem\n") \
        == [(1, "trainss.design.problem")]
    upward = '''
from .errors import InputError
from . import plots, parameters
import trainss.stability

class Family:
    def plant(self):
        from .statespace import plant_from_matrices
        import casadi
        from . import __version__
        return plant_from_matrices
'''
    assert upward_imports("trainss.model", upward) == [
        "line 4: trainss.stability is not below trainss.model",
        "line 8 (inside a function): trainss.statespace is not below trainss.model",
        "line 10 (inside a function): trainss is not below trainss.model",
    ]
    assert upward_imports("trainss.harness.reproduce", "def f():\n    from .. import __version__\n") == []
    assert function_imports("trainss.model", upward) == [("Family.plant", 8), ("Family.plant", 10)]
    assert upward_imports("trainss.model", "from .nowhere import x\n") == [
        "line 1: trainss.nowhere is not in the layer table"]


# ---- the modules of a package ------------------------------------------------------------------------
def package_import_graph(modules: dict[str, str]) -> dict[str, set[str]]:
    """Module -> the modules of its own package it imports at module level (a package is its __init__)."""
    names = set(modules)
    graph: dict[str, set[str]] = {}
    for module, source in modules.items():
        package = module.rsplit(".", 1)[0]
        if package == "trainss":
            continue
        graph[module] = set()
        for _, target in module_level_imports(module, source):
            target = target if target in names else f"{target}.__init__"
            if target != module and target.startswith(package + ".") and target in names:
                graph[module].add(target)
    return graph


def test_the_modules_of_a_package_import_each_other_without_a_circle():
    graphlib.TopologicalSorter(package_import_graph(MODULES)).prepare()  # raises CycleError on a circle


# ---- one home for each job (docs/architecture.md, "One of each job") -----------------------------------
# Each check finds, by (room, enclosing function), what only one module may do; what else does it today
# is listed with the reason or with who removes it, and an entry that no longer matches fails, so the
# lists only shrink.
EIGEN_SOLVES = frozenset({"eig", "eigvals", "eigh", "eigvalsh"})
EIGEN_HOMES = ("_critical", "model")  # `_critical.eigensystem`; stacked over speeds: `SpeedModel.eigenvalues`
OTHER_EIGENPROBLEMS = {  # not the state matrix of a system
    ("_branches", "companion_roots"): "the unit cell's roots in s, batched 2d x 2d companions (the quartic's check)",
    ("_branches", "_eigen_cells"): "a bogie car's d x d unit cell: its companions' eigenvalues and vectors over k",
    ("waves", "wavenumbers"): "the infinite train's transfer-matrix pencil in k",
    ("solvers", "_pencil_eig_dense"): "the dense reference route of the banded shift-invert solver",
    ("comfort", "en12299_lateral_comfort_from_psd"): "a window's covariance (symmetric Toeplitz halves)",
    ("buffeting", "_correlated_coefficients"): "a Corcos field's Hermitian cross-spectral matrix, factored",
    ("buffeting", "_loads"): "a Corcos field's Hermitian cross-spectral matrix, factored",
    ("active", "Modal.__init__"): "a loop's modal form for its frequency responses (the stability verdicts use "
                                  "_critical.eigensystem)",
    ("active", "_Node.__init__"): "the certificate's eigenbasis (and Schur split) of the loop matrix over a speed "
                                  "interval",
    ("active", "_below_one"): "the Perron root of the certificate's nonnegative coupling matrix (when its "
                              "bounds do not decide)",
    ("active", "_smallest_alpha"): "rho(S - I/2) per frequency, the lower bound of mu in the disk margin's search",
    ("active", "_delay_margin"): "the loop transfer L(jw)'s eigenvalues, where an equal delay destabilises",
    ("active", "_delay_margin.moduli"): "the loop transfer L(jw)'s eigenvalues, where an equal delay destabilises",
    ("active", "_factor"): "the field's Hermitian cross-spectral matrix, factored (the skyhook tuner's)",
    ("active", "_gramian_factor"): "a controller's Gramian, factored for its balanced truncation",
    ("active", "_inverse_sqrt"): "D12' D12 and D21 D21', the H-infinity problem's normalisation",
    ("active", "_central"): "rho(X Y), the H-infinity coupling condition",
    ("active", "_stabilizing_riccati"): "the Riccati solution's definiteness",
    ("active", "hinf_norm"): "the Hamiltonian of the H-infinity norm's imaginary-axis test",
    ("active", "is_below"): "the Hamiltonian of the H-infinity norm's imaginary-axis test",
    ("ride", "spectral_factor"): "the Hermitian factor L L^H of a random source's cross-spectral matrix",
}
INSTABILITY_TESTS_ELSEWHERE: dict[tuple[str, str], str] = {}  # to `_critical`'s classifiers
TOO_LARGE_ELSEWHERE: dict[tuple[str, str], str] = {}  # to a refusal of `_limits`
VALIDITY_PHRASES = ("tunnel clearance", "small-angle", "outside the linear model", "linear model is out of range")
VALIDITY_WORDING_ELSEWHERE = {  # not the warning's wording
    ("harness", "<module>"): "the anchor of docs/paper-notes.md's section on it, linear-validity-...-small-angles",
}
TRAIN_TYPE_CHECK_HOMES = ("_arguments", "parameters")  # `check_params`; the class's own module
MEMORY_ESTIMATES_ELSEWHERE: dict[tuple[str, str], str] = {}  # to an estimate (``*_bytes``) of `_limits`


def _scoped(source: str | ast.Module, wanted) -> list[tuple[str, int]]:
    """(enclosing function or class, dotted, or ``<module>``; line) of every node ``wanted`` accepts."""
    found = []

    def visit(node: ast.AST, scope: str) -> None:
        for child in ast.iter_child_nodes(node):
            if wanted(child):
                found.append((scope or "<module>", child.lineno))
            inner = scope
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                inner = f"{scope}.{child.name}" if scope else child.name
            visit(child, inner)

    visit(_parse(source) if isinstance(source, str) else source, "")
    return found


def _name(node: ast.AST) -> str:
    return node.id if isinstance(node, ast.Name) else node.attr if isinstance(node, ast.Attribute) else ""


def eigen_solves(source: str) -> list[tuple[str, int]]:
    """Calls of a dense eigen-solver (``np.linalg.eigvals``, ``scipy.linalg.eig``, ...)."""
    return _scoped(source, lambda node: isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                   and node.func.attr in EIGEN_SOLVES)


def _is_spectral_abscissa(node: ast.AST) -> bool:
    """A name with "abscissa" in it, or a max over real parts."""
    names = [_name(n) for n in ast.walk(node)]
    reduces = any(isinstance(n, ast.Call) and _name(n.func) == "max" for n in ast.walk(node))
    return any("abscissa" in name for name in names) or (reduces and "real" in names)


def _is_zero_or_tolerance(node: ast.AST) -> bool:
    """The constant 0, or an expression of a tolerance (a name with "tol" in it)."""
    if isinstance(node, ast.Constant):
        return type(node.value) in (int, float) and node.value == 0
    return any("tol" in _name(n).lower() for n in ast.walk(node))


def instability_tests(source: str) -> list[tuple[str, int]]:
    """Comparisons of a spectral abscissa with 0 or a tolerance (a stability test of its own)."""
    return _scoped(source, lambda node: isinstance(node, ast.Compare) and len(node.ops) == 1 and (
        (_is_zero_or_tolerance(node.comparators[0]) and _is_spectral_abscissa(node.left))
        or (_is_zero_or_tolerance(node.left) and _is_spectral_abscissa(node.comparators[0]))))


def too_large_raises(source: str) -> list[tuple[str, int]]:
    """``raise TooLargeError(...)`` statements."""
    def raises(node: ast.AST) -> bool:
        if not isinstance(node, ast.Raise) or node.exc is None:
            return False
        return _name(node.exc.func if isinstance(node.exc, ast.Call) else node.exc) == "TooLargeError"

    return _scoped(source, raises)


def memory_checks_without_an_estimate(source: str) -> list[tuple[str, int]]:
    """``require_memory(what, nbytes)`` calls whose ``nbytes`` is not an estimate (``*_bytes(...)``)."""
    def inline(node: ast.AST) -> bool:
        if not (isinstance(node, ast.Call) and _name(node.func) == "require_memory"):
            return False
        estimate = node.args[1] if len(node.args) > 1 else None
        return not (isinstance(estimate, ast.Call) and _name(estimate.func).endswith("_bytes"))

    return _scoped(source, inline)


def train_type_checks(source: str) -> list[tuple[str, int]]:
    """Type checks of a train written inline: an ``if`` on ``isinstance(..., TrainParameters)`` that raises.

    (Which kind of train, ``BogieTrainParameters`` or the paper's car, is the analysis's own question.)
    """
    def inline(node: ast.AST) -> bool:
        return isinstance(node, ast.If) and any(
            isinstance(n, ast.Call) and _name(n.func) == "isinstance" and len(n.args) == 2
            and "TrainParameters" in [_name(t) for t in ast.walk(n.args[1])] for n in ast.walk(node.test)) \
            and any(isinstance(n, ast.Raise) for statement in node.body for n in ast.walk(statement))

    return _scoped(source, inline)


def validity_wording(source: str) -> list[tuple[str, int]]:
    """String literals that word the linear model's validity (documentation strings do not count)."""
    tree = _parse(source)
    documentation = {id(node.value) for node in ast.walk(tree)
                     if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)}
    return _scoped(tree, lambda node: isinstance(node, ast.Constant) and isinstance(node.value, str)
                   and id(node) not in documentation and any(phrase in node.value for phrase in VALIDITY_PHRASES))


def _found(check, homes: tuple[str, ...] = ()) -> set[tuple[str, str]]:
    return {(_room(module), scope) for module, source in MODULES.items() if _room(module) not in homes
            for scope, _ in check(source)}


@pytest.mark.parametrize("check, homes, elsewhere", [
    (eigen_solves, EIGEN_HOMES, OTHER_EIGENPROBLEMS),
    (instability_tests, ("_critical",), INSTABILITY_TESTS_ELSEWHERE),
    (too_large_raises, ("_limits",), TOO_LARGE_ELSEWHERE),
    (memory_checks_without_an_estimate, ("_limits",), MEMORY_ESTIMATES_ELSEWHERE),
    (train_type_checks, TRAIN_TYPE_CHECK_HOMES, {}),
    (validity_wording, ("_validity",), VALIDITY_WORDING_ELSEWHERE),
], ids=["eigen-solves", "instability-tests", "too-large-refusals", "memory-estimates", "train-type-checks",
        "validity-wording"])
def test_each_job_has_one_home(check, homes, elsewhere):
    found = _found(check, homes)
    assert found - set(elsewhere) == set(), f"{check.__name__} outside {homes} (docs/architecture.md)"
    assert set(elsewhere) - found == set(), "moved home: take these entries off the list"


def function_imports(module: str, source: str) -> list[tuple[str, int]]:
    """Imports of trainss modules inside a function or class: none is needed (nothing reaches up).

    Only heavy optional third-party packages are imported inside functions; ``if TYPE_CHECKING:``
    blocks stand at module level.
    """
    tree = _parse(source)
    return [(scope, line) for scope, line in _scoped(tree, lambda node: isinstance(node, (ast.Import, ast.ImportFrom))
                                                     and bool(trainss_imports(module, ast.unparse(node))))
            if scope != "<module>"]


# (room, function) -> why it imports a trainss module; none is left (buffeting.forces now stands below field)
FUNCTION_IMPORTS_ELSEWHERE: dict[tuple[str, str], str] = {}


def test_no_trainss_module_is_imported_inside_a_function():
    found = {(_room(module), scope) for module, source in MODULES.items()
             for scope, _ in function_imports(module, source)}
    assert found - set(FUNCTION_IMPORTS_ELSEWHERE) == set(), "imports inside functions (docs/architecture.md)"
    assert set(FUNCTION_IMPORTS_ELSEWHERE) - found == set(), "moved to module level: take these entries off the list"


def test_the_one_home_checks_find_what_they_forbid():
    bad = '''
import numpy as np, scipy.linalg
def f(A, self, sys):
    """No tunnel clearance here: documentation."""
    s = np.linalg.eigvals(A)
    w, v = scipy.linalg.eig(A)
    if s.real.max() >= 0:
        raise TooLargeError("too big")
    require_memory("a job", 8 * A.size)
    if not isinstance(sys, TrainParameters) or isinstance(A, BogieTrainParameters):
        raise InputTypeError("sys is not a TrainParameters")
    return "exceeds the tunnel clearance", 0 > self.spectral_abscissa, max(s.real) >= -_RTOL * 2
class C:
    def g(self, A, eigs):
        ok = eigensystem(A), A.eigenvalues([1.0]), eigs.real < 0, max(eigs.imag) > 0
        "yaw beyond the small-angle limit: an attribute's documentation"
        require_memory("a job", banded_bytes(4))
        from trainss.model import assemble
        import casadi
        raise errors.TooLargeError
'''
    assert eigen_solves(bad) == [("f", 5), ("f", 6)]
    assert instability_tests(bad) == [("f", 7), ("f", 12), ("f", 12)]
    assert too_large_raises(bad) == [("f", 8), ("C.g", 20)]
    assert memory_checks_without_an_estimate(bad) == [("f", 9)]
    assert train_type_checks(bad) == [("f", 10)]
    assert train_type_checks("if not isinstance(p, BogieTrainParameters):\n    raise InputError('no')\n") == []
    assert validity_wording(bad) == [("f", 12)]
    assert function_imports("trainss.active", bad) == [("C.g", 18)]
    assert function_imports("trainss.design._objectives", "if TYPE_CHECKING:\n    from .problem import P\n") == []
    circle = {"trainss.pkg.__init__": "from .a import x\n", "trainss.pkg.a": "from .b import y\n",
              "trainss.pkg.b": "from trainss.pkg import z\ndef f():\n    from .a import x\n"}
    assert package_import_graph(circle) == {"trainss.pkg.__init__": {"trainss.pkg.a"},
                                            "trainss.pkg.a": {"trainss.pkg.b"},
                                            "trainss.pkg.b": {"trainss.pkg.__init__"}}
    with pytest.raises(graphlib.CycleError):
        graphlib.TopologicalSorter(package_import_graph(circle)).prepare()


# ---- the curated public API (docs/architecture.md) ------------------------------------------------
HARNESS_NAMES = {"Check", "slug", "script_main", "VERDICTS", "KINDS", "PAPER_NOTES", "run_analysis", "print_checks",
                 "printed_tolerance", "NOTES_DOC", "PaperNote", "reproduce", "Reproduction"}
SOLVER_INTERNALS = {"tridiagonal_blocks", "solve_block_tridiagonal", "DENSE_MAX_DOF", "dynamic_stiffness",
                    "eigenvalues_near", "integrate", "integrate_sinusoidal", "harmonic_response",
                    "plant_from_matrices", "eigensystem", "unstable_count"}


def test_the_public_api_is_curated():
    import trainss

    names = trainss.__all__
    assert len(names) <= 100 and len(set(names)) == len(names)
    assert all(hasattr(trainss, name) for name in names)
    assert not (HARNESS_NAMES | SOLVER_INTERNALS) & set(names)
    # no public name hides a module of the package (trainss.plant is the function; its module is statespace)
    assert [name for name in names if _module_exists(f"trainss.{name}")] == []
    # the root lists its names one by one: no star import re-exports a module's whole surface
    tree = _parse(MODULES["trainss.__init__"])
    assert not [node.lineno for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and any(alias.name == "*" for alias in node.names)]


# ---- no module over 900 lines ------------------------------------------------------------------------
MAX_MODULE_LINES = 900
LONG_MODULES_ELSEWHERE: dict[str, str] = {}  # to be split; an entry no longer over the limit fails (it only shrinks)


def test_no_module_is_over_900_lines():
    lines = {path.relative_to(PACKAGE.parent).as_posix(): len(path.read_text().splitlines())
             for path in sorted(PACKAGE.rglob("*.py"))}
    long = {path for path, count in lines.items() if count > MAX_MODULE_LINES}
    assert long - set(LONG_MODULES_ELSEWHERE) == set(), f"modules over {MAX_MODULE_LINES} lines: split them"
    assert set(LONG_MODULES_ELSEWHERE) - long == set(), "no longer over the limit: take these entries off the list"


def test_every_subpackage_is_installed():
    # pyproject.toml lists the packages one by one: a module turned into a package must join the list
    import tomllib

    listed = set(tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(("trainss",) + path.parent.relative_to(PACKAGE).parts) for path in PACKAGE.rglob("__init__.py")}
    assert found == listed
