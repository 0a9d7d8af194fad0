"""The paper audit: every numbered equation (1)-(53) and every constant or claim, checked by computation.

* :mod:`.registry`   the bottom: entry type and statuses, ids, run context, the exact zero test
* :mod:`.numeric`    mpmath settling-time quadratures (numerical evidence for the bounds)
* :mod:`.section2a`  Section II.A: (1)-(11), s_m, mu, g_inf, Lemmas 2.1-2.3
* :mod:`.section2b`  Section II.B: (12)-(30), Theorem 2.1
* :mod:`.section3`   Section III: (31)-(53)

:func:`run_audit` gathers the ``CHECKS`` of the three sections and runs them.
"""
from __future__ import annotations

import time

from .registry import (CLAIM_IDS, EQUATION_IDS, STATUSES, AuditContext, Entry, counts, fnum, markdown_table,
                       sech_to_tanh, zero)

__all__ = ["STATUSES", "AuditContext", "Entry", "run_audit", "EQUATION_IDS", "CLAIM_IDS", "markdown_table",
           "counts", "fnum", "zero", "sech_to_tanh", "checks"]


def checks():
    """[(ids, check)] of every section, in paper order."""
    from . import section2a, section2b, section3
    return section2a.CHECKS + section2b.CHECKS + section3.CHECKS


def _fmt_exc(exc: BaseException) -> str:
    s = f"{exc.__class__.__name__}: {exc}"
    return s if len(s) < 300 else s[:297] + "..."


def run_audit(ctx: AuditContext | None = None, only=None) -> list[dict]:
    """Run every check; return the entries in report order (equations 1-53, then the claims).

    ``only`` (a set of ids) restricts the run to the checks that produce one of those ids.
    Each check returns {id: (status, detail)}; a check that raises yields ``unverifiable`` for its ids.
    """
    ctx = ctx or AuditContext()
    results: dict[str, Entry] = {}
    for ids, fn in checks():
        if only is not None and not (set(ids) & set(only)):
            continue
        t0 = time.perf_counter()
        try:
            out = fn(ctx)
        except Exception as exc:          # a failing check is reported, never counted as a proof
            out = {i: ("unverifiable", f"the check raised {_fmt_exc(exc)}") for i in ids}
        ctx.timings[",".join(ids)] = time.perf_counter() - t0
        for i in ids:
            if i not in out:
                out[i] = ("unverifiable", "the check produced no result for this id")
        for i, (status, detail) in out.items():
            results[i] = Entry(i, status, detail)
    order = [i for i in EQUATION_IDS + CLAIM_IDS if i in results] + sorted(set(results) - set(EQUATION_IDS + CLAIM_IDS))
    return [results[i].as_dict() for i in order]
