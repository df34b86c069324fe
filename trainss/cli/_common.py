"""Argument helpers shared by the commands: train selection, values, ranges, JSON."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._limits import MEMORY_ENV, memory_limit_override, parse_size, require_points
from ..model import TERM_ALIASES, TERM_GROUPS
from ..parameter_sets import preset
from ..parameters import TrainParameters

__all__ = ["Command", "UsageError", "add_train_arguments", "add_memory_argument", "add_without_argument",
           "memory_limit_from_args",
           "train_from_args", "config_table", "parse_value", "parse_range", "parse_values", "print_json"]


class UsageError(Exception):
    """Bad command-line input (exit status 2)."""


@dataclass(frozen=True)
class Command:
    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int | None]


def parse_value(text: str) -> Any:
    """A --set value as int, float, bool or string; never evaluated.

    Examples
    --------
    >>> from trainss.cli._common import parse_value
    >>> parse_value("5"), parse_value("3e7"), parse_value("inf"), parse_value("true"), parse_value("x")
    (5, 30000000.0, inf, True, 'x')
    >>> parse_value("1,2")
    (1, 2)
    """
    text = text.strip()
    if "," in text:
        return tuple(parse_value(t) for t in text.split(","))
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _range_numbers(text: str, name: str) -> list[float]:
    """The finite numbers of ``START:STOP:STEP`` or of one number."""
    try:
        numbers = [float(p) for p in text.split(":")]
    except ValueError:
        raise UsageError(f"{name} = {text!r} is not START:STOP:STEP") from None
    if not all(math.isfinite(x) for x in numbers) or len(numbers) not in (1, 3):
        raise UsageError(f"{name} = {text!r} is not START:STOP:STEP with finite numbers")
    return numbers


def _stepped(start: float, stop: float, step: float, text: str, name: str) -> np.ndarray:
    """start, start + step, ... to stop (included); step points from start to stop."""
    spans = (stop - start) / step
    require_points(name, spans + 1)
    if not abs(step) > 1e-12 * max(abs(start), abs(stop)):
        raise UsageError(f"{name} = {text!r}: STEP is below the resolution of START and STOP "
                         "(1e-12 of them); give a larger STEP")
    count = int(math.floor(spans + 1e-9)) + 1
    values = start + step * np.arange(count)
    if abs(stop - values[-1]) > 1e-9 * max(1.0, abs(stop)):
        values = np.append(values, stop)
    return values


def parse_range(text: str, name: str = "range") -> np.ndarray:
    """``START:STOP:STEP`` (STOP included) as an array; a single number is one point.

    Examples
    --------
    >>> from trainss.cli._common import parse_range
    >>> parse_range("0:1:0.25").tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    numbers = _range_numbers(text, name)
    if len(numbers) == 1:
        return np.array(numbers)
    start, stop, step = numbers
    if step <= 0 or stop < start:
        raise UsageError(f"{name} = {text!r} needs STEP > 0 and STOP >= START")
    return _stepped(start, stop, step, text, name)


def parse_values(text: str, name: str = "values") -> np.ndarray:
    """Comma-separated numbers and ``START:STOP:STEP`` ranges, in the order given.

    A range may run down (STOP < START, with STEP of either sign: its size
    is the step); STOP is included.

    Examples
    --------
    >>> from trainss.cli._common import parse_values
    >>> parse_values("83.3,97.2,111.1").tolist(), parse_values("300:200:50").tolist()
    ([83.3, 97.2, 111.1], [300.0, 250.0, 200.0])
    >>> parse_values("50,100:120:10").tolist()
    [50.0, 100.0, 110.0, 120.0]
    """
    items = [item.strip() for item in text.split(",")]
    if not all(items):
        raise UsageError(f"{name} = {text!r} has an empty item; give numbers or START:STOP:STEP ranges "
                         "separated by commas")
    parts = []
    for item in items:
        numbers = _range_numbers(item, name)
        if len(numbers) == 1:
            parts.append(np.array(numbers))
            continue
        start, stop, step = numbers
        if step == 0 or (step < 0 and stop > start):
            raise UsageError(f"{name} = {item!r}: STEP must be nonzero and point from START to STOP")
        parts.append(_stepped(start, stop, abs(step) if stop >= start else -abs(step), item, name))
    return np.concatenate(parts)


def add_memory_argument(parser: argparse.ArgumentParser) -> None:
    """--max-memory SIZE: the memory limit of this run (see `trainss._limits`)."""
    parser.add_argument("--max-memory", metavar="SIZE", default=None,
                        help=f"refuse work estimated above SIZE (e.g. 8G; 'none': no limit; default "
                             f"${MEMORY_ENV} or half of this machine's memory)")


def memory_limit_from_args(args: argparse.Namespace):
    """A context that applies --max-memory for the command's run."""
    text = getattr(args, "max_memory", None)
    return contextlib.nullcontext() if text is None else memory_limit_override(parse_size(text))


def add_without_argument(parser: argparse.ArgumentParser) -> None:
    """--without GROUP (repeatable): term groups of the model switched off."""
    names = TERM_GROUPS + tuple(TERM_ALIASES)
    parser.add_argument("--without", action="append", default=[], metavar="GROUP", choices=names,
                        help="switch a term group off (repeatable): " + ", ".join(names))


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """--preset, --config and repeated --set field=value."""
    parser.add_argument("--preset", default="sakuma2008-table2", help="built-in parameter set")
    parser.add_argument("--config", help="TOML file of parameter fields (applied after the preset)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="change one field (repeatable; applied last)")


def train_from_args(args: argparse.Namespace, other_tables: tuple[str, ...] = ()) -> TrainParameters:
    """The train that --preset, --config and --set describe (``other_tables`` of the config are
    another reader's)."""
    params = preset(args.preset)
    if args.config:
        params = TrainParameters.from_toml(args.config, base=params, other_tables=other_tables)
    changes = {}
    for item in args.set:
        if "=" not in item:
            raise UsageError(f"--set {item!r} is not FIELD=VALUE")
        key, value = item.split("=", 1)
        changes[key.strip()] = parse_value(value)
    return params.replace(**changes) if changes else params


def config_table(path: str, name: str) -> dict:
    """The table ``[name]`` of a TOML config file ({} without one).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from trainss.cli._common import config_table
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "c.toml"
    >>> _ = path.write_text("U = 80.0\\n[buffeting]\\nC_E = 0.03\\n")
    >>> config_table(str(path), "buffeting")
    {'C_E': 0.03}
    """
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read the TOML file {path!r}: {getattr(exc, 'strerror', None) or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UsageError(f"invalid TOML in {path}: {exc}") from None
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise UsageError(f"TOML in {path}: {name} = {table!r} is not a table ([{name}])")
    return table


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    return obj


def print_json(data: dict) -> None:
    """Print JSON (non-finite numbers become null)."""
    json.dump(_clean(data), sys.stdout, indent=2)
    sys.stdout.write("\n")
