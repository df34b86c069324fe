"""Rows of the reproduction report: the paper's numbers and claims beside trainss's.

Every analysis module of ``trainss.harness.analyses``
defines ``FIGURE`` (an id such as ``"fig08"``), ``TITLE`` and
``run(out_dir) -> list[Check]`` (optionally ``run(out_dir, fast=False)``); it
writes its PNG(s) into ``out_dir``. Each `Check` is one row of one kind:

- **paper-quantitative** (`Check.quantitative`): a number the paper prints,
  with the tolerance its printed precision allows; verdict *yes* or *no*.
- **paper-qualitative** (`Check.qualitative`): a claim in the paper's words,
  the model's evidence and the criterion applied to it; verdict *agrees* or
  *contradicts*.
- **verification** (`Check.verification`): an internal check of trainss (two
  routes, a closed form, a file read back) with its tolerance; *pass* or
  *fail*. Not a comparison with the paper.
- **context** (`Check.context`): a number the paper does not give; no verdict.
- **not-comparable** (`Check.not_comparable`): a statement of the paper that
  cannot be tested at all, with the reason.

A row may point (``see``) to a section of ``docs/paper-notes.md``, where the
paper's inconsistencies and the model's reconstructions are written out, and
carry a ``warning`` when a response leaves the linear model's range.
"""

from __future__ import annotations

import inspect
import math
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import TypeGuard

from .._validity import CLEARANCE, OUTSIDE, SMALL_ANGLE_RAD
from ..errors import InputError, InputTypeError

__all__ = ["Check", "KINDS", "VERDICTS", "PAPER_NOTES", "PaperNote", "NOTES_DOC", "printed_tolerance",
           "print_checks", "script_main", "run_analysis", "slug"]

KINDS = ("paper-quantitative", "paper-qualitative", "verification", "context", "not-comparable")
"""The kinds of row, in the order the report lists them."""

VERDICTS = {"paper-quantitative": ("yes", "no"), "paper-qualitative": ("agrees", "contradicts"),
            "verification": ("pass", "fail"), "context": ("no verdict",),
            "not-comparable": ("not comparable",)}
"""The verdicts each kind of row can have."""

NOTES_DOC = "docs/paper-notes.md"
"""The repository file holding the notes that rows point to (``see``)."""


def slug(title: str) -> str:
    """The anchor a Markdown renderer gives a heading (GitHub's rule).

    Parameters
    ----------
    title : str
        The heading's text.

    Returns
    -------
    str

    Examples
    --------
    >>> from trainss.harness.report import slug
    >>> slug("gamma = (epsilon - 1)/r_h")
    'gamma--epsilon---1r_h'
    """
    text = re.sub(r"[^\w\- ]", "", title.strip().lower())
    return text.replace(" ", "-")


@dataclass(frozen=True)
class PaperNote:
    """A section of docs/paper-notes.md: anchor, title, gist.

    Attributes
    ----------
    anchor : str
        The section's anchor (the slug of its heading).
    title : str
        The section's heading.
    summary : str
        Its gist, printed in the report.
    known_limit : bool
        True where the note is a known limit of the paper or of the model
        (listed in the report's known-limits part).

    Examples
    --------
    >>> from trainss.harness.report import PAPER_NOTES
    >>> note = PAPER_NOTES["two-reference-stiffnesses-k0"]
    >>> note.link
    'docs/paper-notes.md#two-reference-stiffnesses-k0'
    """

    anchor: str
    title: str
    summary: str
    known_limit: bool = False

    @property
    def link(self) -> str:
        """Path and anchor of the section in the repository."""
        return f"{NOTES_DOC}#{self.anchor}"


def _notes(*notes: PaperNote) -> dict[str, PaperNote]:
    for note in notes:  # the anchor is the one a Markdown renderer gives the doc's heading
        if note.anchor != slug(note.title):
            raise InputError(f"anchor {note.anchor!r} is not the heading's {slug(note.title)!r}")
    return {note.anchor: note for note in notes}


PAPER_NOTES: dict[str, PaperNote] = _notes(
    PaperNote("two-reference-stiffnesses-k0", "Two reference stiffnesses (k0)",
              "Section 3 scales by k0 = k_b = 3.53e5 N/m, Sections 2 and 3.5 by k0 = 1.0e4 N/m; Section 2's "
              "footnote conversions and Fig. 5 fit neither exactly. trainss carries k0 explicitly and compares "
              "in SI wherever the paper gives SI.", known_limit=True),
    PaperNote("the-articulated-car-bands-of-figs-3-5", "The articulated-car bands of Figs. 3-5",
              "Mode 1's band edges cannot depend on beta in this model, yet the paper moves them from "
              "0.69-0.71 Hz (beta = 0.72) to 0.71-0.73 Hz (beta = 1): its beta = 1 case used other data.",
              known_limit=True),
    PaperNote("band-edges-read-off-the-figures", "Band edges read off the figures",
              "The paper prints band edges to two decimals, read off its plots; the model's closed forms "
              "differ from some of them in the last digit."),
    PaperNote("the-minimum-phase-velocity", "The minimum phase velocity",
              "The paper's c_ph,min of about 37 m/s is its beta = 1 reading; Table 1/2/3 cars give 35.6 m/s in "
              "vacuum and 35.3 m/s in Table 3's flow."),
    PaperNote("the-100-m-wavelength-of-table-3", "The 100 m wavelength of Table 3",
              "Section 3.5 places the resonance at c_ph,min, which belongs to lambda = 2 l_car = 50 m, but "
              "Table 3 lists lambda_E = 100 m, whose resonance is near 70 m/s.", known_limit=True),
    PaperNote("the-30-m-phase-lag-typo", "The 30 m phase-lag typo",
              "The text's lag 2 pi (2/3) for lambda_E = 30 m is a typo for 2 pi (5/6), which its own "
              "Fig. 14(b) shows.", known_limit=True),
    PaperNote("first-motion-signs-of-fig-11", "First-motion signs of Fig. 11",
              "The paper names cars 1 and 3 positive and 2 and 5 negative; the force at t = 0 alternates in "
              "sign from car to car, and the model's cars move + - + - +."),
    PaperNote("quarter-cycle-lead-of-y-over-alpha", "Quarter-cycle lead of y over alpha",
              "The forces' quarter-cycle lead of lateral over yaw survives in the response only without the "
              "support dampers, which delay y and alpha by different angles."),
    PaperNote("transient-size-and-duration", "Transient size and duration",
              "The paper's 'an order of magnitude larger' transients are read off its plots; the model's "
              "peak-to-steady ratios are 2.5-3.5."),
    PaperNote("what-the-coriolis-terms-are", "What 'the Coriolis terms' are",
              "Part 2's sentence lists a friction term as the second Coriolis term; the gyroscopic pair is "
              "+2 chi mu l u alpha' and -2 chi mu l u y'. Removing the pair leaves symmetric curves."),
    PaperNote("the-friction-ratio-of-table-1", "The friction ratio of Table 1",
              "Table 1 says C_N = C_T/1.4, the text C_N/C_T = 1.4; the dispersion relation hardly depends on "
              "either."),
    PaperNote("the-part-1-reconstruction-and-its-switches", "The Part 1 reconstruction and its switches",
              "Part 1's finite-train equations are not available: the end-car terms (nose, tail, base and "
              "form drag) are reconstructed and can be switched off; finite-train flutter speeds are results "
              "of the reconstruction, not of the paper.", known_limit=True),
    PaperNote("the-pressure-gradient-group-gamma", "The pressure-gradient group gamma",
              "Undefined in Part 2; trainss uses gamma = 0. It leaves the dispersion relation and Fig. 8 alone "
              "but moves the reconstructed flutter speed.", known_limit=True),
    PaperNote("c-the-still-air-damping", "c, the still-air damping",
              "No value is printed anywhere; trainss uses c = 0.", known_limit=True),
    PaperNote("incompressible-slender-body-flow", "Incompressible slender-body flow",
              "Potential-flow slender-body forces with quasi-steady friction: no pressure waves, no separated "
              "flow beyond the prescribed travelling force, rigid cars, small linear motions, no wheel-rail "
              "dynamics; the paper itself treats u > 90 as indicative.", known_limit=True),
    PaperNote("linear-validity-clearance-and-small-angles", "Linear validity: clearance and small angles",
              f"A response larger than {CLEARANCE}, or a yaw beyond {SMALL_ANGLE_RAD:g} rad, is {OUTSIDE}; "
              "results and report rows say so.", known_limit=True),
    PaperNote("finite-trains-and-end-modes", "Finite trains and end modes",
              "A finite train's free ends hold modes outside the infinite train's bands and can diverge below "
              "every infinite-train wave.", known_limit=True),
)
"""Sections of ``docs/paper-notes.md`` by anchor (the doc holds the full text)."""


def _decimal_places(text: str) -> tuple[float, float]:
    """The value of a printed number and one unit of its last digit."""
    try:
        number = Decimal(text.strip())
    except InvalidOperation:
        raise InputError(f"paper = {text!r} is not a number as printed (e.g. '0.91', '104', '1.0e3')") \
            from None
    exponent = number.as_tuple().exponent  # 'n', 'N' or 'F' for NaN, sNaN and infinity
    if not number.is_finite() or not isinstance(exponent, int):
        raise InputError(f"paper = {text!r} is not a finite number")
    unit = Decimal(1).scaleb(exponent)
    return float(number), float(unit)


def printed_tolerance(text: str, approximate: bool = False) -> tuple[float, float]:
    """Value and tolerance of a number as the paper prints it.

    A number printed plainly is good to half a unit of its last digit; one the
    paper marks as approximate (``≃ 104``, "about", "approximately") to one
    unit.

    Parameters
    ----------
    text : str
        The number as printed, e.g. ``"0.91"``, ``"104"``, ``"1.0e3"``.
    approximate : bool
        The paper marks it as approximate.

    Returns
    -------
    tuple of float
        ``(value, atol)``.

    Examples
    --------
    >>> from trainss.harness.report import printed_tolerance
    >>> printed_tolerance("0.91")
    (0.91, 0.005)
    >>> printed_tolerance("104", approximate=True)
    (104.0, 1.0)
    """
    value, unit = _decimal_places(text)
    return value, unit if approximate else unit / 2


def _is_number(x: object) -> TypeGuard[float]:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _finite(x: object) -> TypeGuard[float]:
    return _is_number(x) and math.isfinite(float(x))


def _plain(x):
    """numpy scalars as Python numbers and bools."""
    if hasattr(x, "item") and callable(x.item) and not isinstance(x, (str, bytes)):
        return x.item()
    return x


@dataclass(frozen=True)
class Check:
    """One report row: the paper's number or claim beside trainss's.

    Build rows with the constructors `quantitative`, `qualitative`,
    `verification`, `context` and `not_comparable`. Calling ``Check(...)``
    directly with the first seven fields still works: the kind is then
    inferred (a numeric ``paper`` with ``rtol``: paper-quantitative; no
    ``paper``: context; otherwise not-comparable).

    Parameters
    ----------
    figure : str
        Figure or study id, e.g. ``"fig08"``.
    quantity : str
        What is compared, with its conditions (unique within the figure).
    paper : float or str or None
        The paper's value, or its claim in its words.
    value : float or str or None
        What trainss computes (the evidence of a qualitative row).
    unit : str
        Unit of ``value`` (and of ``paper``/``reference`` when numeric).
    rtol : float or None
        Relative tolerance (absolute when the reference value is 0).
    note : str
        Why the values differ, or what the row shows; the reason of a
        not-comparable row.
    kind : str
        One of `KINDS`; ``""`` infers it.
    atol : float or None
        Absolute tolerance, in ``unit``.
    reference : float or str or None
        The expected value of a verification row.
    holds : bool or None
        The verdict of a qualitative row (True: agrees), or of a
        verification without a numeric reference (True: pass).
    criterion : str
        How the verdict is reached from the evidence.
    see : str
        Anchor of a section of ``docs/paper-notes.md`` (`PAPER_NOTES`).
    warning : str
        Set when the evidence lies outside the linear model's range.

    Examples
    --------
    >>> c = Check.quantitative("fig08", "u at coalescence, k = pi", "104", 103.25, "1", approximate=True)
    >>> c.kind, c.agreement, round(c.relative_difference, 4)
    ('paper-quantitative', 'yes', -0.0072)
    >>> Check("fig08", "u, k = pi", 104.0, 103.25, "1", rtol=0.01).agreement  # inferred kind
    'yes'
    """

    figure: str
    quantity: str
    paper: float | str | None
    value: float | str | None
    unit: str = ""
    rtol: float | None = None
    note: str = ""
    kind: str = ""
    atol: float | None = None
    reference: float | str | None = None
    holds: bool | None = None
    criterion: str = ""
    see: str = ""
    warning: str = ""

    def __post_init__(self) -> None:
        for name in ("paper", "value", "reference", "holds", "rtol", "atol"):
            object.__setattr__(self, name, _plain(getattr(self, name)))
        for name in ("figure", "quantity"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name).strip():
                raise InputError(f"{name} = {getattr(self, name)!r} must be a non-empty string")
        for name in ("unit", "note", "criterion", "see", "warning"):
            if not isinstance(getattr(self, name), str):
                raise InputTypeError(f"{name} = {getattr(self, name)!r} must be a string")
        for name in ("rtol", "atol"):
            tol = getattr(self, name)
            if tol is not None and not (_is_number(tol) and math.isfinite(tol) and tol >= 0):
                raise InputError(f"{name} = {tol!r} is out of range; allowed range: finite numbers >= 0, "
                                 "or None")
        if self.holds is not None and not isinstance(self.holds, bool):
            raise InputTypeError(f"holds = {self.holds!r} must be True, False or None")
        if self.see and self.see not in PAPER_NOTES:
            raise InputError(f"see = {self.see!r} is not a section of {NOTES_DOC}; allowed: "
                             + ", ".join(PAPER_NOTES))
        kind = self.kind or self._inferred_kind()
        if kind not in KINDS:
            raise InputError(f"kind = {self.kind!r} is not valid; choose from {KINDS}")
        explicit = bool(self.kind)  # a row built the old way (kind inferred) is not held to the new rules
        object.__setattr__(self, "kind", kind)
        problem = self._kind_problem() if explicit else None
        if problem:
            raise InputError(f"{self.figure} {self.quantity!r}: {problem}")

    def _inferred_kind(self) -> str:
        if _is_number(self.paper) and (self.rtol is not None or self.atol is not None):
            return "paper-quantitative"
        return "context" if self.paper is None else "not-comparable"

    def _kind_problem(self) -> str | None:
        if self.kind == "paper-quantitative":
            if not _finite(self.paper) or (self.rtol is None and self.atol is None):
                return "a paper-quantitative row needs a finite numeric paper value and rtol or atol"
        elif self.kind == "paper-qualitative":
            if not isinstance(self.paper, str) or not self.paper.strip() or self.holds is None:
                return "a paper-qualitative row needs the paper's claim (str) and holds (bool)"
            if not self.criterion.strip():
                return "a paper-qualitative row needs a criterion"
        elif self.kind == "verification":
            numeric = _finite(self.reference) and (self.rtol is not None or self.atol is not None)
            if not numeric and self.holds is None:
                return "a verification row needs a numeric reference with rtol or atol, or holds (bool)"
            if self.paper is not None:
                return "a verification row has no paper value (use reference)"
        elif self.kind == "not-comparable" and not self.note.strip() and self.paper is not None \
                and not _is_number(self.paper):
            return "a not-comparable row needs its reason (note)"
        return None

    # ---- constructors -------------------------------------------------------------------------
    @classmethod
    def quantitative(cls, figure: str, quantity: str, paper: str | float, value: float | None,
                     unit: str = "", *, rtol: float | None = None, atol: float | None = None,
                     approximate: bool = False, note: str = "", see: str = "",
                     warning: str = "") -> Check:
        """A number the paper prints, against trainss's; yes or no.

        Parameters
        ----------
        figure : str
            Figure or study id.
        quantity : str
            What is compared.
        paper : str or float
            The paper's number as printed (``"0.91"``): its tolerance is then
            `printed_tolerance` (``approximate`` for "≃"); or a float, with
            ``rtol`` or ``atol`` saying why that tolerance.
        value : float or None
            trainss's value (None or NaN: trainss gives none, verdict "no").
        unit : str
            Unit of both.
        rtol, atol : float, optional
            Relative and absolute tolerances (added), for a float ``paper``.
        approximate : bool
            The paper marks its number as approximate.
        note : str
            Why they differ, or what the row shows.
        see : str
            Anchor in `PAPER_NOTES`.
        warning : str
            Linear-validity warning.

        Returns
        -------
        Check

        Examples
        --------
        >>> from trainss.harness.report import Check
        >>> c = Check.quantitative("fig04b", "Mode 2 lower edge", "0.91", 0.9018, "Hz")
        >>> c.atol, c.agreement
        (0.005, 'no')
        """
        criterion = ""
        if isinstance(paper, str):
            if rtol is not None or atol is not None:
                raise InputError("rtol/atol are derived from a printed paper value; pass paper as a float "
                                 "to give them")
            paper, atol = printed_tolerance(paper, approximate)
            criterion = f"printed {'approximately ' if approximate else ''}{paper:g}: ±{atol:g} {unit}".strip()
        return cls(figure, quantity, paper, value, unit, rtol=rtol, note=note, kind="paper-quantitative",
                   atol=atol, criterion=criterion, see=see, warning=warning)

    @classmethod
    def qualitative(cls, figure: str, quantity: str, claim: str, evidence: float | str | None, agrees: bool,
                    unit: str = "", *, criterion: str, note: str = "", see: str = "",
                    warning: str = "") -> Check:
        """A claim in the paper's words and the model's evidence.

        Parameters
        ----------
        figure : str
            Figure or study id.
        quantity : str
            What the claim is about.
        claim : str
            The paper's claim, in its words.
        evidence : float or str or None
            What trainss computes.
        agrees : bool
            Whether the evidence meets ``criterion``.
        unit : str
            Unit of the evidence.
        criterion : str
            The test applied to the evidence (e.g. ``"ratio < 0.5"``).
        note : str
            What the row shows.
        see : str
            Anchor in `PAPER_NOTES`.
        warning : str
            Linear-validity warning.

        Returns
        -------
        Check

        Examples
        --------
        >>> from trainss.harness.report import Check
        >>> growth = 0.97
        >>> Check.qualitative("fig17", "growth at 37 m/s", "amplitude greatly increases with time", growth,
        ...                   growth >= 2, criterion="last/first third >= 2").agreement
        'contradicts'
        """
        return cls(figure, quantity, claim, evidence, unit, note=note, kind="paper-qualitative",
                   holds=bool(agrees), criterion=criterion, see=see, warning=warning)

    @classmethod
    def verification(cls, figure: str, quantity: str, value: float | str | None,
                     reference: float | str | None = None, unit: str = "", *, rtol: float | None = None,
                     atol: float | None = None, passed: bool | None = None, criterion: str = "",
                     note: str = "") -> Check:
        """An internal check of trainss with its tolerance; pass or fail.

        Parameters
        ----------
        figure : str
            Figure or study id.
        quantity : str
            What is checked.
        value : float or str or None
            trainss's result.
        reference : float or str, optional
            The independent value it must match (closed form, second route).
        unit : str
            Unit of both.
        rtol, atol : float, optional
            Tolerances for a numeric reference (added; rtol is absolute when
            the reference is 0).
        passed : bool, optional
            The verdict, when it is not a numeric comparison.
        criterion : str
            The test, when ``passed`` is given.
        note : str
            What the check shows.

        Returns
        -------
        Check

        Examples
        --------
        >>> from trainss.harness.report import Check
        >>> Check.verification("fig11", "RK4 vs exact", 3.6e-11, 0.0, "1", atol=1e-3).agreement
        'pass'
        """
        return cls(figure, quantity, None, value, unit, rtol=rtol, note=note, kind="verification",
                   atol=atol, reference=reference, holds=None if passed is None else bool(passed),
                   criterion=criterion)

    @classmethod
    def context(cls, figure: str, quantity: str, value: float | str | None, unit: str = "", *,
                note: str = "", see: str = "", warning: str = "") -> Check:
        """A number the paper does not give; no verdict.

        Parameters
        ----------
        figure : str
            Figure or study id.
        quantity : str
            What the number is.
        value : float or str or None
            trainss's value.
        unit : str
            Its unit.
        note : str
            What it shows.
        see : str
            Anchor in `PAPER_NOTES`.
        warning : str
            Linear-validity warning.

        Returns
        -------
        Check

        Examples
        --------
        >>> from trainss.harness.report import Check
        >>> Check.context("fig11", "V_E for St = 0.1", 50.57, "m/s").agreement
        'no verdict'
        """
        return cls(figure, quantity, None, value, unit, note=note, kind="context", see=see, warning=warning)

    @classmethod
    def not_comparable(cls, figure: str, quantity: str, statement: str, reason: str, *,
                       value: float | str | None = None, unit: str = "", see: str = "") -> Check:
        """A statement of the paper that cannot be tested at all, and why.

        Parameters
        ----------
        figure : str
            Figure or study id.
        quantity : str
            What the statement is about.
        statement : str
            The paper's statement.
        reason : str
            Why it cannot be tested (required).
        value : float or str, optional
            Whatever trainss can say beside it.
        unit : str
            Unit of ``value``.
        see : str
            Anchor in `PAPER_NOTES`.

        Returns
        -------
        Check

        Examples
        --------
        >>> from trainss.harness.report import Check
        >>> Check.not_comparable("fig04a", "agreement with Manabe (2002)", "agree very well",
        ...                      "Manabe's data are not available").agreement
        'not comparable'
        """
        if not isinstance(reason, str) or not reason.strip():
            raise InputError(f"reason = {reason!r}: a not-comparable row must say why")
        return cls(figure, quantity, statement, value, unit, note=reason, kind="not-comparable", see=see)

    # ---- verdict ------------------------------------------------------------------------------
    def _compared(self) -> tuple[float, float] | None:
        """(target, value) when the row compares two finite numbers, else None."""
        target = self.paper if self.kind == "paper-quantitative" else self.reference
        value = self.value
        if (self.kind in ("paper-quantitative", "verification") and _finite(target)
                and (self.rtol is not None or self.atol is not None) and _finite(value)):
            return float(target), float(value)
        return None

    def _tolerance_at(self, target: float) -> float:
        """The absolute tolerance about a finite target; rtol or atol is set."""
        target = abs(float(target))
        if self.atol is None and target == 0 and self.rtol is not None:
            return float(self.rtol)
        return (self.atol or 0.0) + (self.rtol or 0.0) * target

    @property
    def comparable(self) -> bool:
        """True when the row compares two finite numbers."""
        return self._compared() is not None

    @property
    def relative_difference(self) -> float | None:
        """(value - target)/|target| (the difference when target is 0), or None.

        The target is the paper's value, or a verification's reference.
        """
        compared = self._compared()
        if compared is None:
            return None
        target, value = compared
        if target == 0:
            return value
        return (value - target) / abs(target)

    @property
    def tolerance(self) -> float | None:
        """The absolute tolerance on the value, or None where there is none."""
        target = self.paper if self.kind == "paper-quantitative" else self.reference
        if not _finite(target) or (self.rtol is None and self.atol is None):
            return None
        return self._tolerance_at(target)

    @property
    def agreement(self) -> str:
        """The verdict: one of `VERDICTS` for the row's kind."""
        if self.kind == "paper-qualitative":
            return "agrees" if self.holds else "contradicts"
        if self.kind == "context":
            return "no verdict"
        if self.kind == "not-comparable":
            return "not comparable"
        if self.kind == "verification" and self.holds is not None:
            return "pass" if self.holds else "fail"
        yes, no = VERDICTS[self.kind]
        compared = self._compared()
        if compared is None:
            return no
        target, value = compared
        return yes if abs(value - target) <= self._tolerance_at(target) else no

    @property
    def note_link(self) -> str:
        """``docs/paper-notes.md#anchor`` of the row's note, or ``""``."""
        return PAPER_NOTES[self.see].link if self.see else ""

    def to_dict(self) -> dict:
        """The row as a JSON-ready dict, with the derived fields.

        Returns
        -------
        dict

        Examples
        --------
        >>> d = Check("fig03", "f at k = pi", 0.71, 0.7114, "Hz", rtol=0.02).to_dict()
        >>> d["agreement"], d["kind"]
        ('yes', 'paper-quantitative')
        """
        return {"figure": self.figure, "quantity": self.quantity, "paper": self.paper,
                "value": self.value, "unit": self.unit, "rtol": self.rtol,
                "relative_difference": self.relative_difference, "agreement": self.agreement,
                "note": self.note, "kind": self.kind, "atol": self.atol, "reference": self.reference,
                "tolerance": self.tolerance, "criterion": self.criterion, "see": self.note_link,
                "warning": self.warning}


def _fmt(x) -> str:
    if isinstance(x, float):
        return f"{x:.4g}"
    return "-" if x is None else str(x)


def print_checks(checks: list[Check], file=None) -> None:
    """Print checks as an aligned text table.

    Parameters
    ----------
    checks : list of Check
        The rows.
    file : file-like, optional
        Where to print (default stdout).

    Examples
    --------
    >>> print_checks([Check("fig08", "u, k = pi", 104.0, 103.25, "1", rtol=0.01)])
    fig08 u, k = pi paper 104 trainss 103.2 1 -0.72 % yes
    """
    file = file or sys.stdout
    for c in checks:
        rel = c.relative_difference
        rel_text = "" if rel is None else f"{100 * rel:+.2f} %"
        target = c.reference if c.kind == "verification" else c.paper
        print(f"{c.figure:10s} {c.quantity:55s} {'ref.' if c.kind == 'verification' else 'paper'} "
              f"{_fmt(target):>10s}  trainss {_fmt(c.value):>10s} "
              f"{c.unit:6s} {rel_text:>10s}  {c.agreement}" + (f"  ({c.note})" if c.note else ""), file=file)


def script_main(run: Callable[..., list[Check]], argv: list[str] | None = None) -> None:
    """Entry point of an analysis script.

    ``python -m trainss.harness.analyses.figXX [--fast] [OUT_DIR]`` runs ``run(OUT_DIR)``
    (default ``out``; ``--fast`` passes ``fast=True`` where ``run`` takes it)
    and prints its checks.

    Parameters
    ----------
    run : callable
        The analysis's ``run(out_dir)`` or ``run(out_dir, fast=False)``.
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     script_main(lambda out: [Check("demo", "one", 1.0, 1.0, rtol=0.1)], [tmp])
    demo one paper 1 trainss 1 +0.00 % yes
    """
    args = list(sys.argv[1:] if argv is None else argv)
    fast = "--fast" in args
    args = [a for a in args if a != "--fast"]
    out = Path(args[0]) if args else Path("out")
    out.mkdir(parents=True, exist_ok=True)
    print_checks(run_analysis(run, out, fast=fast))


def run_analysis(run: Callable[..., list[Check]], out_dir: Path, fast: bool = False) -> list[Check]:
    """Call an analysis's ``run``, passing ``fast`` where it takes it.

    ``fast=True`` asks for coarser grids where the conclusions (the verdicts)
    do not change; analyses without a ``fast`` parameter run as usual.

    Parameters
    ----------
    run : callable
        ``run(out_dir)`` or ``run(out_dir, fast=False)``.
    out_dir : Path
        Where the analysis writes its files.
    fast : bool
        Ask for the fast mode.

    Returns
    -------
    list of Check
        What ``run`` returns.

    Examples
    --------
    >>> from pathlib import Path
    >>> from trainss.harness.report import Check, run_analysis
    >>> def run(out_dir, fast=False):
    ...     return [Check.context("demo", "grid points", 10 if fast else 1000)]
    >>> run_analysis(run, Path("."), fast=True)[0].value
    10
    """
    try:
        takes_fast = "fast" in inspect.signature(run).parameters
    except (TypeError, ValueError):
        takes_fast = False
    return run(out_dir, fast=fast) if takes_fast else run(out_dir)

