"""Rewrite explicit ``raise ValueError(`` / ``raise TypeError(`` in the package as InputError / InputTypeError.

Run after merging code that still raises the builtins (tests/test_errors.py fails on them):
``python tools/input_errors.py``. Each validation then maps to exit status 2 on the command line.
"""

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "trainss"


def rewrite(path: Path) -> bool:
    text = path.read_text()
    new = re.sub(r"\braise ValueError\(", "raise InputError(", text)
    new = re.sub(r"\braise TypeError\(", "raise InputTypeError(", new)
    # doctests that show the raised exception
    new = re.sub(r"^(\s+)ValueError: ", r"\1trainss.errors.InputError: ", new, flags=re.M)
    new = re.sub(r"^(\s+)TypeError: ", r"\1trainss.errors.InputTypeError: ", new, flags=re.M)
    if new == text:
        return False
    names = [n for n in ("InputError", "InputTypeError") if re.search(rf"raise {n}\(", new)]
    if not names:
        path.write_text(new)
        return True
    depth = len(path.relative_to(ROOT).parts) - 1
    module = "." * (depth + 1) + "errors"
    existing = re.search(rf"^from {re.escape(module)} import (.+)$", new, flags=re.M)
    if existing:
        have = {n.strip() for n in existing.group(1).split(",")}
        line = f"from {module} import {', '.join(sorted(have | set(names)))}"
        new = new[:existing.start()] + line + new[existing.end():]
    else:
        # after the last top-level relative import (or the __future__ import)
        # before the first relative import, else after the last import (or the docstring)
        line = f"from {module} import {', '.join(names)}"
        first = re.search(r"^from \.[\w.]* import .+$", new, flags=re.M)
        if first:
            new = new[:first.start()] + line + "\n" + new[first.start():]
        else:
            body = ast.parse(new).body
            imports = [node for node in body if isinstance(node, (ast.Import, ast.ImportFrom))]
            end = (imports[-1] if imports else body[0]).end_lineno
            lines = new.split("\n")
            new = "\n".join(lines[:end] + ["", line] + lines[end:])
    path.write_text(new)
    return True


if __name__ == "__main__":
    changed = [p for p in sorted(ROOT.rglob("*.py")) if p.name != "errors.py" and rewrite(p)]
    print("\n".join(str(p) for p in changed) or "nothing to change", file=sys.stderr)
