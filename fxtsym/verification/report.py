"""The verification report (``fxtsym verify``): which of the paper's statements hold, and whether they hold for a scenario's gains.

Writes ``OUT/report.md`` (summary table at the top), ``OUT/report.json`` and
``OUT/phi_certificate.json`` (the full phi certificate, re-checkable with
:func:`fxtsym.verification.checker.check_certificate`).  Three parts, and the flight prediction
(:mod:`fxtsym.verification.flight_margin`: the hover loop linearised, its eigenvalues and its margins in the
motor lag and the control rate; a :class:`~fxtsym.verification.flight_margin.FlightWarning` when it is
predicted unstable or outside a margin -- a warning, not a failure: the exit status is unchanged):

1. the paper audit (:mod:`fxtsym.verification.audit`): every equation (1)-(53) and every constant/claim,
   each holds / corrected / fails / unverifiable with what was computed;
2. the phi certificate for ``--lambda`` (default 3): an arb proof that phi_lambda > 0 on R or a
   proved counterexample, the minimum of phi and where it is, the exact positivity window of
   lambda (rigorously bracketed), and the design range admissible under (7);
3. the gains report for the scenario: every condition of Lemmas 2.1-2.2 and Theorem 2.1 with
   the scenario's gains and rigorous disturbance bounds, the settling-time bounds, phi_lambda_x1 > 0
   and whether lambda_x1 and lambda_omega are in the admissible range.

Exit status: 0 when every check the scenario relies on holds (the gain conditions, phi_lambda_x1 > 0,
lambda_x1 and lambda_omega admissible, and phi > 0 and admissibility of the requested --lambda);
1 otherwise, with a one-line reason.  The paper's own failing claims ((9), (25), s_m, g_inf, ...)
are reported but do not change the exit status.  Bad input (a lambda that is not a positive
finite number, a malformed scenario) is a one-line error with exit status 2 (see fxtsym.cli).
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..core.errors import InputError

__all__ = ["verify", "VerifyResult", "summary_line"]


@dataclass
class VerifyResult:
    report: dict
    failures: list = field(default_factory=list)
    out_dir: Path | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failures

    def reason(self) -> str:
        return "; ".join(self.failures)


def _lam(value) -> float:
    from ..core.numeric import check_lambda
    if isinstance(value, str):
        try:
            value = float(value.strip())
        except ValueError:
            raise InputError(f"--lambda={value!r} is not a number; it must be a positive finite number") from None
    return check_lambda(value, "--lambda")


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


class _Certs:
    """certify_phi results by lambda, computed once per run."""

    def __init__(self):
        self.by_lam = {}

    def get(self, lam):
        from .certificate import certify_phi
        if lam not in self.by_lam:
            self.by_lam[lam] = certify_phi(lam)
        return self.by_lam[lam]


def _phi_section(lam, cert, design, brackets):
    from .certificate import check_certificate
    lo_b, hi_b = brackets
    d = cert.to_dict()
    rechecked = bool(check_certificate(d))
    mid = d["regions"]["middle"]
    l7 = design["condition_7_lower_exclusive"]
    admissible = bool(lam > l7 and cert.positive)
    with_cond7 = lam > l7
    summary = {
        "status": cert.status,
        "boxes": mid["boxes"],
        "min_lower_bound": mid["min_lower_bound"],
        "near0_eps": d["regions"]["near0"]["eps"],
        "near0_phi_lower_bound": d["regions"]["near0"]["phi_lower_bound"],
        "tail_R": d["regions"]["tail"]["R"],
        "tail_proved": d["regions"]["tail"]["proved"],
        "seconds": cert.seconds,
        "prec_bits": cert.prec,
    }
    certificate = dict(d)
    certificate["summary"] = summary
    certificate["rechecked"] = rechecked
    import mpmath as mp
    with mp.workdps(30):
        window = [float(1 / mp.tanh(1) - mp.mpf(1) / 2), float(mp.mpf(hi_b.lam_star))]
    phi = {
        "lambda": lam,
        "positive": bool(cert.positive),
        "min": cert.min,
        "argmin": cert.argmin,
        "infimum_at_infinity": cert.argmin is None and cert.positive,
        "window": window,
        "window_note": ("phi_lambda > 0 on R exactly for lambda in [window[0], window[1]): window[0] = 1/tanh(1) - 1/2 "
                        "(closed form, included, certified at c = -1/2), window[1] = lambda_hi (excluded); both ends "
                        "rigorously bracketed in window_brackets"),
        "window_brackets": {"lo": [lo_b.lo, lo_b.hi], "hi": [hi_b.lo, hi_b.hi], "lo_exact": lo_b.exact,
                            "hi_star": hi_b.lam_star, "lo_counterexample_x": lo_b.counterexample_x,
                            "hi_counterexample_x": hi_b.counterexample_x},
        "in_window": bool(cert.positive),
        "condition_7": {"lower_exclusive": l7, "held": bool(with_cond7)},
        "design_range": {"lower_exclusive": l7, "upper_exclusive_bracket": design["upper_exclusive_bracket"],
                         "upper_star": design["upper_star"], "proved_inside": design["proved_inside"]},
        "admissible": admissible,
        "certificate": certificate,
    }
    if not cert.positive and cert.counterexample is not None:
        try:
            at_cex = float(cert.phi_counterexample_mp) if cert.phi_counterexample_mp else cert.phi_counterexample_upper
        except (TypeError, ValueError):
            at_cex = cert.phi_counterexample_upper
        if at_cex is not None and not (isinstance(cert.min, float) and cert.min <= at_cex):
            # the (non-rigorous) grid search of the minimum missed the negative dip: report the proved point instead
            phi["min"], phi["argmin"] = at_cex, cert.counterexample
            phi["min_str"] = cert.phi_counterexample_mp or cert.phi_counterexample_upper_str
            phi["min_note"] = ("the mpmath grid search of the minimum did not find the negative dip; min/argmin are "
                               "phi at the proved counterexample, an upper bound of the true minimum")
    if not cert.positive:
        phi["counterexample"] = {"x": cert.counterexample, "phi_upper": cert.phi_counterexample_upper,
                                 "phi_upper_str": cert.phi_counterexample_upper_str,
                                 "psi_upper": cert.psi_counterexample_upper, "phi_mpmath": cert.phi_counterexample_mp,
                                 "claim": cert.claim()}
    phi["claim"] = cert.claim()
    return phi, rechecked


def _examples(scn, bounds):
    pg, ag = scn.position, scn.attitude
    ex = {
        "position": [dict(axis=ax, k_s=pg.K_s[i], delta_s=bounds["d1_dot"][i] + bounds["d2"][i], lambda_s=pg.lambda_s)
                     for i, ax in enumerate("xyz")],
        "attitude": [dict(axis=ax, k=ag.K0[i], delta=bounds["d3"][i], **{"lambda": ag.lambda_omega})
                     for i, ax in enumerate("xyz")],
        "bounds": bounds,
    }
    # the literal reading of Section IV's d2 (as m/s^2), for the sec4_units entry
    try:
        from . import conditions as C
        from .bounds import sup_abs
        from ..scenarios import T
        raw = [sup_abs(e, T, bounds["horizon"]).upper for e in scn.disturbances.d2]
        ds = [bounds["d1_dot"][i] + raw[i] for i in range(3)]
        mu_s = C.mu(pg.lambda_s)
        ratio = [d / mu_s for d in ds]
        ex["literal_units"] = dict(delta_s=ds, ratio=ratio, k_s=list(pg.K_s),
                                   violated=[ax for i, ax in enumerate("xyz") if not pg.K_s[i] > ratio[i]])
    except Exception:          # informative only
        pass
    return ex


def _gains_section(scn, lam_req, phi, certs, design):
    from . import gains as Gm
    bounds = Gm.disturbance_bounds(scn)
    rep = Gm.scenario_conditions(scn, bounds)
    entries = []
    for axis, c in rep.conditions:
        e = dict(axis=axis, **c.as_dict())
        e["relied_on"] = True
        entries.append(e)
    l7 = design["condition_7_lower_exclusive"]
    extra = []
    for name, lamv, axis, why in (
            ("lambda_x1", scn.position.lambda_x1, "position", "Theorem 2.1 uses Lemma 2.3: phi_lambda_x1 > 0"),
            ("lambda_omega", scn.attitude.lambda_omega, "attitude", "(53) is used through Lemma 2.2; admissible = (7) and phi > 0")):
        cert = certs.get(lamv)
        cex = cert.claim() if not cert.positive else ""
        if name == "lambda_x1":
            extra.append(dict(axis=axis, id="Lemma 2.3 b)", statement=f"phi_lambda_x1 > 0 on R (lambda_x1 = {lamv:g})",
                              lhs=cert.min if cert.positive else cert.phi_counterexample_upper, op=">", rhs=0.0,
                              held=bool(cert.positive),
                              detail=(f"arb certificate, {cert.regions['middle']['boxes']} boxes; min phi = {cert.min:.6g}"
                                      if cert.positive else "counterexample: " + cex), relied_on=True,
                              reason=f"position: phi_lambda_x1 is not positive for lambda_x1 = {lamv:g}: {cex}"))
        adm = bool(lamv > l7 and cert.positive)
        why_not = "; ".join(x for x in ((f"(7) needs {name} > {l7:.10g}" if not lamv > l7 else ""),
                                        (f"phi_{name} is not positive: {cex}" if not cert.positive else "")) if x)
        extra.append(dict(axis=axis, id="design range", statement=f"{name} = {lamv:g} in the admissible range "
                          f"((7) and phi > 0): ({l7:.10g}, lambda_hi ~ {design['upper_star'][:12]})",
                          lhs=lamv, op="in", rhs=None, held=adm,
                          detail=f"{why}; (7): {lamv > l7}, phi_{name} > 0 proved: {bool(cert.positive)}", relied_on=True,
                          reason=f"{axis}: {name} = {lamv:g} is outside the admissible range: {why_not}"))
    why_req = "; ".join(x for x in (
        ("phi_lambda is not positive: " + phi["claim"] if not phi["positive"] else ""),
        (f"violates (7): lambda <= 1.5/tanh(1) = {l7:.10g}" if not lam_req > l7 else "")) if x)
    extra.append(dict(axis="-", id="--lambda", statement=f"phi_lambda > 0 on R and (7) for the requested lambda = {lam_req:g}",
                      lhs=lam_req, op="in", rhs=None, held=bool(phi["admissible"]),
                      detail="positive and admissible" if phi["admissible"] else why_req, relied_on=True,
                      reason=f"--lambda {lam_req:g}: {why_req}"))
    entries += extra
    settling = [dict(axis=a, **b.as_dict()) for a, b in rep.settling]
    return entries, settling, bounds, rep


def _fixed_time_section(scn, bounds, certs):
    """Theorem F of the fixed-time variant (:mod:`fxtsym.quadrotor.fixed_time`) for the scenario's gains and
    disturbance bounds (its [fixed_time] values, or the defaults): the settling certificate and its checker's verdict."""
    from .settling_certificate import certify_settling
    from .settling_checker import settling_failures
    phi_x1 = certs.get(scn.position.lambda_x1)
    sc = certify_settling(scn, bounds, phi_x1)
    d = json.loads(json.dumps(_jsonable(sc.to_dict())))
    fails = settling_failures(d, json.loads(json.dumps(_jsonable(phi_x1.to_dict())))) if sc.proved else []
    axes = [dict(axis=a.axis, delta_s=a.delta_s, mu_lo=a.mu["mu_lo"], T_s_max=a.T_s_max, beta_s=a.beta_s,
                 T_slide=a.T_slide, T_max=a.T_max, premises=a.premises) for a in sc.axes]
    region = None
    if scn.vehicle.rotors is not None and scn.practical is not None:
        from .fixed_time_region import fixed_time_region
        region = fixed_time_region(scn, bounds)
    return {"proved": sc.proved, "accepted": bool(sc.proved and not fails), "checker_failures": fails,
            "T_max": sc.T_max, "kappa_x1": sc.axes[0].kappa_x1, "a_x1": sc.axes[0].a_x1, "axes": axes,
            "variant_flown": getattr(scn.controller, "variant", "paper") == "fixed_time",
            **({"rotor_region": region} if region is not None else {})}, sc


def _fixed_time_markdown(ft) -> list:
    """The section of report.md on Theorem F, beside (25)."""
    T = f"{ft['T_max']:.6g} s" if ft["T_max"] is not None else "none (premises violated)"
    L = ["## The fixed-time variant: Theorem F beside (25)", "",
         f"(25) of the paper's law is +oo (g_inf of (10) diverges); the fixed-time variant F1 "
         f"(`fxtsym.quadrotor.fixed_time`, kappa_x1 = {ft['kappa_x1']:g}, a = {ft['a_x1']:g}) has the finite bound "
         f"**T_max = {T}** for these gains and disturbance bounds, proved with arb (`settling_certificate.json`; "
         f"independent checker: {'accepted' if ft['accepted'] else 'NOT accepted'}).  "
         + ("This scenario flies that variant." if ft["variant_flown"] else
            "(This scenario flies another variant; the bound is what F1 would have with its gains.)"), "",
         "| axis | delta_s | mu_s >= | T_s,max (24) | beta_s | sliding phase | T_max |", "|---|---|---|---|---|---|---|"]
    for a in ft["axes"]:
        L.append(f"| {a['axis']} | {_f(a['delta_s'])} | {_f(a['mu_lo'])} | {_f(a['T_s_max'])} s | {_f(a['beta_s'])} | "
                 f"{_f(a['T_slide'])} s | {_f(a['T_max'])} s |")
    reg = ft.get("rotor_region")
    if reg is not None:
        L += ["", f"On this vehicle's rotors (`fxtsym.verification.fixed_time_region`, derived from the collective and tilt "
                  f"limits): {reg['statement']}; assumed: {reg['assumptions']}."]
    return L + [""]


def verify(scenario_path=None, lam=3.0, out_dir=None, *, force: bool = False) -> VerifyResult:
    """Run the whole verification; write the report files if ``out_dir`` is given.

    ``out_dir`` follows the rule of :mod:`fxtsym.core.files` (``force`` lifts the rule about files
    fxtsym verify did not write).  On Ctrl-C, what is finished is written (``report.json`` with
    ``"partial": true`` and the parts done; ``phi_certificate.json`` if the certificate was done)
    and :class:`fxtsym.core.interrupt.Interrupted` is raised."""
    t0 = time.perf_counter()
    from .. import scenarios as scenario_mod
    from ..core.files import OutputFolder
    from .audit import AuditContext, counts, run_audit
    from .positivity_brackets import admissible_design_range, positivity_range
    lam = _lam(lam)
    scn = scenario_mod.load(scenario_path, check_gains=False)     # the gain conditions are reported below
    folder = OutputFolder(out_dir, "verify", force=force) if out_dir is not None else None
    stage, done = "the phi certificate", {}
    try:
        certs = _Certs()
        cert = certs.get(lam)
        done["phi_certificate"] = cert
        stage = "the positivity range of lambda"
        brackets = positivity_range(6)
        design = admissible_design_range(6)
        phi, rechecked = _phi_section(lam, cert, design, brackets)
        done["phi"] = phi
        stage = "the gains report"
        gains_entries, settling, bounds, rep = _gains_section(scn, lam, phi, certs, design)
        from .airframe import airframe_checks
        gains_entries += airframe_checks(scn, bounds)
        practical = None
        if getattr(scn.controller, "variant", "paper") == "practical":
            from .practical_bounds import practical_guarantees
            positive = bool(certs.get(scn.position.lambda_x1).positive and certs.get(scn.attitude.lambda_omega).positive)
            practical = practical_guarantees(scn, bounds, positive)
        done.update(gains=gains_entries, settling_times=settling, disturbance_bounds=bounds)
        stage = "the settling certificate of the fixed-time variant"
        fixed_time, settling_cert = _fixed_time_section(scn, bounds, certs)
        done["fixed_time"] = fixed_time
        done["settling_certificate"] = settling_cert
        stage = "the flight prediction"
        from .flight_margin import report_section
        flight = report_section(scn)
        done["flight_prediction"] = flight
        stage = "the paper audit"
        ctx = AuditContext(lam=lam, phi_cert=cert, design=design, examples=_examples(scn, bounds))
        ctx.shared["fixed_time"] = fixed_time
        ctx.shared["positivity_range"] = brackets
        if 3.0 in certs.by_lam:
            ctx.shared["cert3"] = certs.by_lam[3.0]
        equations = run_audit(ctx)
    except KeyboardInterrupt:
        if folder is None:
            raise
        from ..core.interrupt import Interrupted
        _write_partial(folder, scn, lam, stage, done, time.perf_counter() - t0)
        raise Interrupted(f"interrupted during {stage}; the finished parts are in {folder.path} "
                          f"(report.json marked partial)") from None
    failures = []
    for g in gains_entries:
        if g["relied_on"] and not g["held"]:
            if g.get("reason"):
                failures.append(g["reason"])
            else:
                failures.append(f"{g['axis']}: {g['id']} {g['statement']} is violated ({g['lhs']:.6g} {g['op']} "
                                f"{g['rhs']:.6g} is false)")
    if not rechecked:
        failures.append("the phi certificate did not pass the independent checker")
    if not bounds.get("rigorous"):
        failures.append("disturbance bounds not rigorous for " + ", ".join(bounds.get("not_rigorous", [])))
    if getattr(scn.controller, "variant", "paper") == "fixed_time" and not fixed_time["accepted"]:
        failures.append("the settling certificate of the fixed-time variant is not proved or not accepted by its "
                        "checker: " + "; ".join(fixed_time["checker_failures"] or ["premises violated"]))
    report = {
        "equations": equations,
        "phi": phi,
        "gains": gains_entries,
        "settling_times": settling,
        "disturbance_bounds": bounds,
        "scenario": {"name": scn.name, "file": scn.source, "horizon_s": bounds["horizon"]},
        "audit_counts": counts(equations),
        **({"practical": practical} if practical is not None else {}),
        "fixed_time": fixed_time,
        "flight_prediction": flight,
        "exit_status": 0 if not failures else 1,
        "failures": failures,
    }
    res = VerifyResult(report=report, failures=failures)
    if flight["warnings"]:
        import warnings
        from .flight_margin import FlightWarning
        for w in flight["warnings"]:
            warnings.warn(FlightWarning(w), stacklevel=2)
    res.seconds = time.perf_counter() - t0
    report["seconds"] = res.seconds
    report["audit_timings_s"] = ctx.timings
    if folder is not None:
        folder.write_text("report.json", json.dumps(_jsonable(report), indent=1, default=str) + "\n")
        folder.write_text("phi_certificate.json", json.dumps(_jsonable(cert.to_dict()), indent=1) + "\n")
        folder.write_text("settling_certificate.json", json.dumps(_jsonable(settling_cert.to_dict()), indent=1) + "\n")
        folder.write_text("report.md", _markdown(report, rep))
        folder.finish()
        res.out_dir = folder.path
    return res


def _write_partial(folder, scn, lam, stage, done, seconds):
    """What an interrupted verify finished: report.json (partial), phi_certificate.json, a short report.md."""
    finished = [k for k in ("phi_certificate", "phi", "gains", "flight_prediction") if k in done]
    report = {"partial": True, "interrupted_during": stage, "finished": finished, "lambda": lam,
              "scenario": {"name": scn.name, "file": scn.source}, "seconds": seconds}
    for k in ("phi", "gains", "settling_times", "disturbance_bounds", "flight_prediction"):
        if k in done:
            report[k] = done[k]
    if "phi_certificate" in done:
        cert = done["phi_certificate"]
        report["phi_claim"] = cert.claim()
        folder.write_text("phi_certificate.json", json.dumps(_jsonable(cert.to_dict()), indent=1) + "\n")
    if done.get("settling_certificate") is not None:
        folder.write_text("settling_certificate.json",
                          json.dumps(_jsonable(done["settling_certificate"].to_dict()), indent=1) + "\n")
    folder.write_text("report.json", json.dumps(_jsonable(report), indent=1, default=str) + "\n")
    md = [f"# fxtsym verify: {scn.name} (partial: interrupted)", "",
          f"Interrupted during {stage} after {seconds:.1f} s; no verdict is given.", "",
          f"Finished: {', '.join(finished) or 'nothing'}."]
    if "phi_certificate" in done:
        md += ["", f"phi certificate, lambda = {lam:g}: {done['phi_certificate'].claim()} "
                   f"(`phi_certificate.json`, re-checkable with verify/check_certificate.py)."]
    folder.write_text("report.md", "\n".join(md) + "\n")
    folder.finish()


# ------------------------------------------------------------------------------------------------
# markdown
# ------------------------------------------------------------------------------------------------

def _f(v, d=6):
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, float) and not math.isfinite(v):
        return "inf"
    return f"{v:.{d}g}"


def _short(detail, n=110):
    return detail if len(detail) <= n else detail[: n - 3] + "..."


def _cell(text) -> str:
    """A markdown table cell: pipes escaped, no newlines."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def _markdown(r, rep) -> str:
    from .audit import markdown_table
    phi, eq, g = r["phi"], r["equations"], r["gains"]
    c = r["audit_counts"]
    held = sum(1 for x in g if x["held"])
    rel_fail = r["failures"]
    L = [f"# fxtsym verify: {r['scenario']['name']}", "",
         f"Scenario file: `{r['scenario']['file']}`; horizon [0, {r['scenario']['horizon_s']:g}] s; "
         f"wall time {r['seconds']:.1f} s.", "",
         "## Summary", "",
         "| check | result |", "|---|---|",
         f"| paper audit ({len(eq)} entries) | {c['holds']} holds, {c['corrected']} corrected, {c['fails']} fails, "
         f"{c['unverifiable']} unverifiable |",
         f"| paper claims that fail | {', '.join(e['id'] for e in eq if e['status'] == 'fails') or 'none'} |",
         f"| printed forms corrected | {', '.join(e['id'] for e in eq if e['status'] == 'corrected') or 'none'} |",
         f"| phi_lambda > 0 on R, lambda = {phi['lambda']:g} | "
         + ("**proved** (arb certificate, re-checked)" if phi["positive"] else
            f"**NO**: {_cell(phi['claim'])}") + " |",
         f"| min phi_lambda | {phi.get('min_str') or _f(phi['min'], 10)} at x = {_f(phi['argmin'], 10) if phi['argmin'] is not None else 'infinity (not attained)'}"
         + (" (phi at the proved counterexample: an upper bound, the grid search missed the dip)" if phi.get("min_note") else "")
         + " |",
         f"| positivity window of lambda | [{phi['window'][0]:.10g}, {phi['window'][1]:.10g}) ; upper end in "
         f"[{phi['window_brackets']['hi'][0]!r}, {phi['window_brackets']['hi'][1]!r}] |",
         f"| admissible design range ((7) and phi > 0) | ({phi['design_range']['lower_exclusive']:.10g}, "
         f"{phi['window'][1]:.10g}); lambda = {phi['lambda']:g} {'inside' if phi['admissible'] else '**outside**'} |",
         f"| scenario checks relied on | {held}/{len(g)} held |",
         f"| disturbance bounds | {_cell(r['disturbance_bounds']['method'])} |",
         f"| flight prediction at hover | {_flight_cell(r['flight_prediction'])} |",
         f"| exit status | {r['exit_status']}" + (": " + _cell("; ".join(rel_fail)) if rel_fail else "") + " |", "",
         "## Paper audit, one line per entry", "",
         "| id | status | summary |", "|---|---|---|"]
    for e in eq:
        L.append(f"| {e['id']} | {e['status']} | {_cell(_short(e['detail']))} |")
    L += ["", f"## phi certificate (lambda = {phi['lambda']:g})", ""]
    cs = phi["certificate"]["summary"]
    L += [f"* status: {cs['status']}; boxes: {cs['boxes']}; smallest proved lower bound of phi on the boxes: "
          f"{_f(cs['min_lower_bound'])}; near 0: phi >= {_f(cs['near0_phi_lower_bound'])} on [0, {cs['near0_eps']!r}]; "
          f"tail lemma from R = {cs['tail_R']} (proved: {cs['tail_proved']}); {cs['seconds']:.3f} s at {cs['prec_bits']} bits.",
          f"* re-checked by the independent checker (fxtsym.verification.checker.check_certificate): {phi['certificate']['rechecked']}; "
          f"the full certificate is in `phi_certificate.json`.",
          f"* minimum {_f(phi['min'], 12)} at x = {_f(phi['argmin'], 12) if phi['argmin'] is not None else 'infinity'} "
          f"(mpmath, 30 digits; reported, not part of the proof).",
          f"* positivity window: phi_lambda > 0 on R iff lambda in [1/tanh(1) - 1/2, lambda_hi), lower end in "
          f"{phi['window_brackets']['lo']}, lambda_hi = {phi['window_brackets']['hi_star']} in {phi['window_brackets']['hi']}.",
          f"* with (7) (lambda > 1.5/tanh(1) = {phi['design_range']['lower_exclusive']:.12g}): admissible "
          f"({phi['design_range']['lower_exclusive']:.10g}, lambda_hi); proved inside {phi['design_range']['proved_inside']}."]
    if not phi["positive"]:
        cx = phi["counterexample"]
        L.append(f"* **phi_lambda is not positive**: {cx['claim']}; "
                 f"phi = {cx['phi_mpmath']} (mpmath).")
    L += ["", "## Gains report", "",
          f"Disturbance bounds (proved upper ends of sup over the horizon; lower ends in report.json): "
          f"sup|d1'| <= {[_f(v, 8) for v in r['disturbance_bounds']['d1_dot']]}, sup|d2| <= "
          f"{[_f(v, 8) for v in r['disturbance_bounds']['d2']]} m/s^2, sup|d3| <= "
          f"{[_f(v, 8) for v in r['disturbance_bounds']['d3']]} rad/s^2, sup|d1' + d2| <= "
          f"{[_f(v, 8) for v in r['disturbance_bounds']['d_s']]}.", "",
          "| axis | check | value | | bound | status |", "|---|---|---|---|---|---|"]
    for x in g:
        L.append(f"| {x['axis']} | {_cell(x['id'] + ' ' + x['statement'])} | {_f(x.get('lhs'))} | {x.get('op', '')} | "
                 f"{_f(x.get('rhs'))} | {'held' if x['held'] else '**violated**'} |")
    L += ["", "| axis | settling-time bound | seconds | note |", "|---|---|---|---|"]
    for b in r["settling_times"]:
        L.append(f"| {b['axis']} | {_cell(b['id'] + ': ' + b['statement'])} | "
                 f"{_f(b['value']) if b['value'] is not None else 'inf'} | {_cell(b['detail'])} |")
    L += ["", "(25) and (9) are infinite because g_inf of (10) diverges (see the audit); the '(25) practical' rows give "
          "the time to |x1| <= 0.01 instead.", ""]
    if r.get("practical"):
        L += _practical_markdown(r["practical"])
    if r.get("fixed_time"):
        L += [""] + _fixed_time_markdown(r["fixed_time"])
    from .flight_margin import markdown as flight_markdown
    L += flight_markdown(r["flight_prediction"])
    L += [
          "## Paper audit, full details", "", markdown_table(eq), ""]
    return "\n".join(L)


def _flight_cell(fp) -> str:
    if not fp["applicable"]:
        return "not predicted: " + _cell(_short(fp["reason"]))
    head = "stable" if fp["stable"] else "**UNSTABLE**"
    return (f"{head} (spectral radius {fp['spectral_radius']:.5f})"
            + (": " + _cell("; ".join(fp["warnings"])) if fp["warnings"] else ""))


def summary_line(res: VerifyResult) -> str:
    """The one-line summary printed by ``fxtsym verify`` and shown in ``fxtsym run``."""
    r = res.report
    c = r["audit_counts"]
    g = r["gains"]
    return (f"audit {c['holds']} holds / {c['corrected']} corrected / {c['fails']} fails / {c['unverifiable']} unverifiable; "
            f"phi_{r['phi']['lambda']:g} > 0: {'proved' if r['phi']['positive'] else 'NO'}; "
            f"scenario checks {sum(1 for x in g if x['held'])}/{len(g)} held")


def _practical_markdown(pr) -> list:
    """The section of report.md on the flight-ready variant's guarantees (fxtsym.verification.practical_bounds)."""
    L = ["## The practical variant: what the paper's guarantees become", "",
         f"Region where no limit is active: {pr['region']}.", "",
         "| axis | delta_s | k_s mu_s | ultimate sup s | ultimate sup e_p (beta_m) | (beta_M) | "
         "ultimate sup s_omega | inside the region |", "|---|---|---|---|---|---|---|---|"]
    for a in pr["axes"]:
        L.append(f"| {a['axis']} | {_f(a['delta_s'])} | {_f(a['k_s'] * a['mu_s'])} | {_f(a['s_bound'])} m/s | "
                 f"{_f(a['e_p_bound_beta_m'])} m | {_f(a['e_p_bound_beta_M'])} m | {_f(a['s_omega_bound'])} rad/s | "
                 f"{'yes' if a['consistent'] else '**no**'} |")
    L += ["", "Still guaranteed inside the region:", ""] + [f"* {x}" for x in pr["hold"]]
    L += ["", "No longer guaranteed:", ""] + [f"* {x}" for x in pr["no_longer_apply"]] + [""]
    return L
