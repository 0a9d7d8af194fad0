r"""The paper audit: every numbered equation (1)-(53) and every constant or claim, checked by computation.

Each entry has an ``id`` (the equation number as printed, "5", "44", or a name such as "s_m",
"mu", "g_inf", "lemma2.3b"), a ``status`` and a ``detail`` that says what was computed:

* ``holds``        the statement was derived or checked (SymPy identity, limit, integral; or
                   interval arithmetic; or mpmath at >= 30 digits repeated at a higher precision;
                   numerical evidence is labelled as such in the detail);
* ``corrected``    the printed form is wrong or garbled; the detail gives the corrected form and
                   what proves it;
* ``fails``        the statement is false; the detail gives the counterexample or computed value;
* ``unverifiable`` nothing can be checked (the reason is given).

This module is the bottom of the audit: the entry type, the ids, the run context and the exact
zero test shared by the checks.  The checks live in :mod:`.section2a` (Section II.A: (1)-(11),
s_m, mu, g_inf, Lemmas 2.1-2.3), :mod:`.section2b` (Section II.B: (12)-(30), Theorem 2.1) and
:mod:`.section3` (Section III: (31)-(53)); the mpmath settling-time quadratures used as
numerical evidence for the bounds are in :mod:`.numeric`.  :func:`fxtsym.verification.audit.run_audit`
gathers and runs them; a check that raises is reported as ``unverifiable`` with the exception,
never as ``holds``.

Nothing is cached on disk; a few SymPy results are shared within one run (:class:`AuditContext`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import sympy as sp

__all__ = ["STATUSES", "AuditContext", "Entry", "EQUATION_IDS", "CLAIM_IDS", "markdown_table", "counts", "fnum",
           "zero", "sech_to_tanh"]

STATUSES = ("holds", "corrected", "fails", "unverifiable")

#: every numbered equation of the paper
EQUATION_IDS = tuple(str(i) for i in range(1, 54))
#: constants and claims, in report order
CLAIM_IDS = (
    "s_m", "mu", "g_inf",
    "lemma2.1_fixed_time", "lemma2.2_T1", "lemma2.2_T2", "lemma2.2_tau_dot", "lemma2.2_fixed_time",
    "lemma2.3a", "lemma2.3b",
    "thm2.1a", "thm2.1b",
    "ibar_approx", "sec3_asymptotic", "sec4_units",
)


@dataclass(frozen=True)
class Entry:
    id: str
    status: str
    detail: str

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"audit entry {self.id}: status {self.status!r} not in {STATUSES}")

    def as_dict(self):
        return {"id": self.id, "status": self.status, "detail": self.detail}


@dataclass
class AuditContext:
    """Inputs of the audit that come from outside the paper.

    ``lam``       the lambda of the phi certificate (``--lambda``), used in Lemma 2.3 b);
    ``phi_cert``  a :class:`fxtsym.verification.certificate.PhiCertificate` for ``lam`` (computed if None);
    ``design``    :func:`fxtsym.verification.positivity_brackets.admissible_design_range` (computed if None);
    ``examples``  numeric examples for the settling-time evidence: a dict with optional keys
                  ``position`` (list of dicts k_s, delta_s, lambda_s, axis) and ``attitude``
                  (list of dicts k, delta, lambda, axis), taken from the scenario by
                  ``fxtsym verify``; paper-like defaults otherwise.
    ``shared``    scratch space for results reused between checks within one run.
    """

    lam: float = 3.0
    phi_cert: Any = None
    design: Any = None
    examples: dict = field(default_factory=dict)
    shared: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    def certificate(self):
        if self.phi_cert is None:
            from ..certificate import certify_phi
            self.phi_cert = certify_phi(self.lam)
        return self.phi_cert

    def design_range(self):
        if self.design is None:
            from ..positivity_brackets import admissible_design_range
            self.design = admissible_design_range(6)
        return self.design

    def once(self, key: str, fn: Callable[[], Any]):
        if key not in self.shared:
            self.shared[key] = fn()
        return self.shared[key]


# ------------------------------------------------------------------------------------------------
# exact zero tests used by the checks
# ------------------------------------------------------------------------------------------------

def sech_to_tanh(expr):
    """Rewrite cosh(z) as 1/sqrt(1 - tanh(z)^2) (exact for real z: cosh z >= 1, sech^2 = 1 - tanh^2)."""
    return expr.replace(lambda e: isinstance(e, sp.cosh), lambda e: 1 / sp.sqrt(1 - sp.tanh(e.args[0]) ** 2))


def zero(expr, *, allow_simplify: bool = True) -> bool:
    """True iff ``expr`` is proved identically zero: first by exact rewriting (expand, powsimp,
    sech^2 = 1 - tanh^2), then, if ``allow_simplify``, by SymPy's simplify.  Never True by sampling."""
    e = sp.sympify(expr)
    if e == 0:
        return True
    for step in (lambda z: sp.expand(z),
                 lambda z: sp.expand(sp.powsimp(sp.expand_power_base(sp.expand(z), force=True), force=True)),
                 lambda z: sp.expand(sech_to_tanh(sp.expand(sp.powsimp(sp.expand(z), force=True))))):
        try:
            if step(e) == 0:
                return True
        except (TypeError, ValueError, RecursionError):
            pass
    if allow_simplify:
        return sp.simplify(e) == 0
    return False


def markdown_table(entries: list[dict]) -> str:
    lines = ["| id | status | detail |", "|---|---|---|"]
    for e in entries:
        d = e["detail"].replace("|", "\\|").replace("\n", " ")
        lines.append(f"| {e['id']} | {e['status']} | {d} |")
    return "\n".join(lines)


def counts(entries: list[dict]) -> dict:
    c = {s: 0 for s in STATUSES}
    for e in entries:
        c[e["status"]] += 1
    return c


def fnum(v, digits: int = 10) -> str:
    """A float for a detail string (inf as 'inf')."""
    if isinstance(v, float) and not math.isfinite(v):
        return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
    return f"{v:.{digits}g}"
