r"""Audit of Section II.B: equations (12)-(30) and Theorem 2.1.

Derivations are done with SymPy on the paper's own building blocks: tau, phi, h enter either
as the exact expressions of :mod:`fxtsym.core.scalar` or, where only their algebraic role matters, as
opaque symbols (TAU, PHI, H, SG = sign(s)) together with the identity d tau/dx = phi proved for
(11) in :mod:`fxtsym.verification.audit.section2a`.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import mpmath as mp
import sympy as sp

from . import numeric as N
from ...core import scalar as S
from .registry import zero
from .section2a import T1, T1f, bound4, delta, k, th1, theta

t = sp.Symbol("t", real=True)
tp = sp.Symbol("t", nonnegative=True)           # time since t0
bm, bM, lb = sp.symbols("beta_m beta_M lambda_beta", positive=True)


def _gains_sym():
    return SimpleNamespace(k_s=sp.Symbol("k_s", positive=True), k_s1=sp.Symbol("k_s1", positive=True),
                           lambda_s=sp.Symbol("lambda_s", positive=True), lambda_x1=sp.Symbol("lambda_x1", positive=True),
                           beta_m=bm, beta_M=bM, lambda_beta=lb)


def check_12_13_18(ctx):
    x1, x2, d1, d2, u = (sp.Function(n)(t) for n in ("x1", "x2", "d1", "d2", "u"))
    f = sp.Function("f")(x1, x2)
    g = sp.Function("g")(x1, x2)
    rhs12 = x2 + d1
    x1dd = sp.diff(rhs12, t).subs(sp.Derivative(x2, t), f + g * u + d2)     # differentiate (12), insert (13)
    ok18 = zero(x1dd - (f + g * u + sp.Derivative(d1, t) + d2))
    # instance: the QUAV error system (42)-(43) with x1 = e_pi, x2 = e_vi
    p, v, pd, d1i, d2i, u0, ad = (sp.Function(n)(t) for n in ("p", "v", "p_d", "d1", "d2", "u0", "a_d"))
    gg = sp.Symbol("g", positive=True)
    e3i = sp.Symbol("delta_i3")
    vd = sp.diff(pd, t)
    ep_dot = (sp.diff(p - pd, t)).subs(sp.Derivative(p, t), v + d1i)         # (31), (35)
    inst12 = zero(ep_dot - ((v - vd) + d1i))
    ev_dot = (u0 - gg * e3i + d2i) - sp.diff(vd, t)                          # (41) with I-bar = I, (35)
    F_inst = -gg * e3i - sp.diff(vd, t)
    inst13 = zero(ev_dot - (F_inst + 1 * u0 + d2i))
    det = (f"the QUAV error system is an instance (SymPy: e_p' = e_v + d1 from (31),(35): {inst12}; e_v' = f + g u0 + d2 "
           f"with f = -g delta_i3 - a_di, g = 1 from (41) with I-bar = I: {inst13}); caveat: Sec. II.B assumes f(0) = 0, "
           f"which this instance violates (f(0) = -g delta_i3 - a_di), but the proof never uses it (the law cancels f)")
    out = {
        "12": ("holds" if ok18 and inst12 else "unverifiable",
               "model definition (x1' = x2 + d1, d1 mismatched); consistency: differentiating (12) and inserting (13) "
               f"gives (18) (SymPy: {ok18}); " + det),
        "13": ("holds" if ok18 and inst13 else "unverifiable",
               "model definition (x2' = f + g u + d2, g != 0); consistency: used in (18) (SymPy: "
               f"{ok18}); " + det),
        "18": ("holds" if ok18 else "unverifiable",
               f"x1'' = d/dt (x2 + d1) = x2' + d1' = f + g u + d1' + d2 (SymPy with x1, x2, d1, d2, u functions of t, "
               f"residual 0: {ok18})"),
    }
    return out


def check_14(ctx):
    G = _gains_sym()
    x1 = sp.Symbol("x1", real=True)
    x1d = sp.Symbol("x1dot", real=True)
    from ...core.general import sliding_variable
    s_code = sliding_variable(x1, x1d, tp, G, S.SYMPY)
    b = S.beta(tp, bm, bM, lb)
    s_pr = x1d + b * S.tau(x1, G.lambda_x1)
    same = zero(s_code - s_pr, allow_simplify=False)
    ss, TAU, B = sp.symbols("s tau beta", real=True)
    sol = sp.solve(sp.Eq(ss, x1d + B * TAU), x1d)
    ok28 = len(sol) == 1 and zero(sol[0] - (ss - B * TAU))
    return {"14": ("holds" if same and ok28 else "unverifiable",
                   f"definition; checked: fxtsym.core.general.sliding_variable is the printed s = x1' + beta tau(x1, lambda_x1) "
                   f"(SymPy: {same}); solving for x1' gives x1' = -beta tau + s ((28), {ok28}), so s = 0 is the reduced "
                   f"dynamics (30)")}


def check_15_16(ctx):
    b_pr = (bM - bm) * (1 - sp.exp(-lb * tp)) + bm
    same = zero(S.beta(tp, bm, bM, lb) - b_pr)
    b0 = sp.simplify(b_pr.subs(tp, 0))
    binf = sp.limit(b_pr, tp, sp.oo)
    bd = sp.diff(b_pr, tp)
    bd_ok = zero(bd - S.beta_dot(tp, bm, bM, lb)) and zero(bd - (bM - bm) * lb * sp.exp(-lb * tp))
    lower = zero(sp.expand(b_pr - bm - (bM - bm) * (1 - sp.exp(-lb * tp))))
    upper = zero(sp.expand(bM - b_pr - (bM - bm) * sp.exp(-lb * tp)))
    ok = same and b0 == bm and binf == bM and bd_ok and lower and upper
    d15 = (f"definition; checked (SymPy, t measured from t0): beta(t0) = {b0}, lim_(t->oo) beta = {binf}, beta' = "
           f"(beta_M - beta_m) lambda exp(-lambda (t - t0)) ({bd_ok}), matching fxtsym.core.scalar.beta/beta_dot ({same}); "
           f"beta - beta_m = (beta_M - beta_m)(1 - e^(-lambda(t-t0))) and beta_M - beta = (beta_M - beta_m) e^(-lambda(t-t0)) "
           f"({lower and upper}). Note: the symbol lambda of (15) is not the lambda of (5); fxtsym calls it lambda_beta")
    d16 = ("condition; checked what it gives: with beta_M > beta_m > 0, (15) gives beta' > 0 and beta_m <= beta(t) < beta_M "
           f"for t >= t0 (identities under (15): {lower and upper}), so beta(t) >= beta_m > 0 as used in (29) and (30), "
           "and beta(t) >= beta(t0 + T_s) = beta_s afterwards, as used for (25)")
    return {"15": ("holds" if ok else "unverifiable", d15), "16": ("holds" if lower and upper and bd_ok else "unverifiable", d16)}


def check_17(ctx):
    lx1, thx1 = sp.Symbol("lambda_x1", positive=True), sp.Symbol("theta_x1", positive=True)
    l7 = sp.Symbol("lambda", positive=True)
    th7 = sp.Symbol("theta", positive=True)
    c7 = l7 - (th7 / 2 + 1) / T1
    c17 = lx1 - (thx1 / 2 + 1) / T1
    inst = zero(c7.subs({l7: lx1, th7: thx1}) - c17)
    bs = sp.Symbol("beta_s", positive=True)
    T1_22 = 2 / ((k - delta) * (th7 - 1))                                    # Lemma 2.2's T1
    Te1 = 2 / (bs * (thx1 - 1))
    ok_te1 = zero(sp.limit(T1_22.subs({k: bs, th7: thx1}), delta, 0) - Te1)
    dr = ctx.design_range()
    return {"17": ("holds" if inst and ok_te1 else "unverifiable",
                   f"condition; (17) is (7) with lambda -> lambda_x1, theta -> theta_x1 (SymPy: {inst}); with s = 0 the "
                   f"x1 dynamics (30) is (6) with k = beta(t) >= beta_s, d = 0, and Lemma 2.2's T1 at k = beta_s, delta -> 0 "
                   f"is T_e1 = 2/(beta_s (theta_x1 - 1)) of Theorem 2.1 ({ok_te1}). Caveat: (17) has no upper bound but the "
                   f"proof of Theorem 2.1 also needs phi_lambda_x1 > 0 (Lemma 2.3), which holds only for lambda_x1 < "
                   f"lambda_hi in [{dr['upper_exclusive_bracket'][0]!r}, {dr['upper_exclusive_bracket'][1]!r}]; admissible: "
                   f"{dr['condition_7_lower_exclusive']:.10g} < lambda_x1 < lambda_hi (see lemma2.3b)")}


def check_19(ctx):
    x1, beta, d1, d2, u = (sp.Function(n)(t) for n in ("x1", "beta", "d1", "d2", "u"))
    Tau = sp.Function("tau")
    f, g = sp.Function("f")(t), sp.Function("g")(t)
    PHI = sp.Symbol("phi")
    s = sp.Derivative(x1, t) + beta * Tau(x1)                                # (14)
    sd = sp.diff(s, t)
    sd = sd.subs(sp.Derivative(Tau(x1), x1), PHI)                            # d tau/dx = phi (proved for (11))
    sd = sd.subs(sp.Derivative(x1, (t, 2)), f + g * u + sp.Derivative(d1, t) + d2)   # (18)
    rhs19 = f + g * u + sp.Derivative(d1, t) + d2 + beta * PHI * sp.Derivative(x1, t) + sp.Derivative(beta, t) * Tau(x1)
    ok = zero(sd - rhs19)
    proved_phi = ctx.shared.get("tau_derivative_is_phi")
    if proved_phi is None:
        from .section2a import check_5_11
        check_5_11(ctx)
        proved_phi = ctx.shared.get("tau_derivative_is_phi")
    st = "holds" if ok and proved_phi else "unverifiable"
    return {"19": (st, f"derived: d/dt of (14) by the chain rule (SymPy, x1 and beta functions of t, tau opaque) is "
                       f"x1'' + beta' tau + beta tau'(x1) x1'; with tau' = phi (the identity proved for (11): {proved_phi}) and "
                       f"x1'' from (18) the residual against (19) is 0 ({ok}); at x1 = 0 too, since tau'(0) = phi(0) = 1/tanh1 "
                       f"(see lemma2.2_tau_dot)")}


def _law_symbols():
    return sp.symbols("F G x1dot beta betadot TAU PHI H SG k_s k_s1 d1dot d2", real=True)


def law20_printed(F, G, x1dot, b, bd, TAU, PHI, H, SG, ks, ks1):
    return -(F + ks * SG * H + b * PHI * (x1dot + ks1 * SG) + bd * TAU) / G


def check_20_26(ctx):
    F, G, x1d, b, bd, TAU, PHI, H, SG, ks, ks1, d1d, d2 = _law_symbols()
    u = law20_printed(F, G, x1d, b, bd, TAU, PHI, H, SG, ks, ks1)
    sdot19 = F + G * u + d1d + d2 + b * PHI * x1d + bd * TAU
    rhs26 = -ks * SG * H + d1d + d2 - ks1 * SG * b * PHI
    ok26 = zero(sp.together(sdot19 - rhs26))
    # the code: fxtsym.core.general.law20 (SymPy backend) against the printed (20) with the exact tau, phi, h
    Gn = _gains_sym()
    x1 = sp.Symbol("x1", real=True)
    fv, gv = sp.Symbol("f", real=True), sp.Symbol("g", real=True)
    from ...core.general import law20
    u_code, s_code = law20(fv, gv, x1, x1d, tp, Gn, S.SYMPY)
    bb = S.beta(tp, bm, bM, lb)
    bbd = S.beta_dot(tp, bm, bM, lb)
    tau1 = S.tau(x1, Gn.lambda_x1)
    s_pr = x1d + bb * tau1
    u_pr = law20_printed(fv, gv, x1d, bb, bbd, tau1, S.phi(x1, Gn.lambda_x1), S.h(s_pr, Gn.lambda_s), sp.sign(s_pr),
                         Gn.k_s, Gn.k_s1)
    code_ok = zero(u_code - u_pr, allow_simplify=False) and zero(s_code - s_pr, allow_simplify=False)
    return {
        "20": ("holds" if code_ok else "unverifiable",
               f"control law (definition); checked: fxtsym.core.general.law20 is the printed (20) with (14), (15), (21) and (11) "
               f"(SymPy, exact: {code_ok}); it divides by g, which Sec. II.B assumes nonzero; that (20) achieves (26) is "
               f"checked under (26)"),
        "26": ("holds" if ok26 else "unverifiable",
               f"derived: (20) substituted into (19) gives s' = -k_s sign(s) h(s) + d1' + d2 - k_s1 sign(s) beta phi "
               f"(SymPy with f, g, tau, phi, h, sign(s) as symbols, g != 0: residual 0 = {ok26}); with (21) "
               f"sign(s) h(s) = sign(s)|s|^(lambda_s tanh s^2), the printed form"),
    }


def check_21(ctx):
    ls = sp.Symbol("lambda_s", positive=True)
    s = sp.Symbol("s", real=True)
    same = zero(S.h(s, ls) - sp.Abs(s) ** (ls * sp.tanh(s**2)))
    sp_ = sp.Symbol("s", positive=True)
    lim = sp.limit(S.h(sp_, ls), sp_, 0, "+")
    return {"21": ("holds" if same and lim == 1 else "unverifiable",
                   f"definition; checked: fxtsym.core.scalar.h is the printed |s|^(lambda_s tanh s^2) ({same}); h -> {lim} as "
                   f"s -> 0 (SymPy limit), h >= mu_s > 0 everywhere (see 'mu'), so k_s sign(s) h(s) is bounded on bounded s "
                   f"(the proof's 'h(s) is bounded by definition' needs s bounded, which part a) gives)")}


def check_22_23(ctx):
    ls, ths, l2, th2 = sp.symbols("lambda_s theta_s lambda theta", positive=True)
    inst22 = zero((l2 - th2 / T1).subs({l2: ls, th2: ths}) - (ls - ths / T1))
    ks, ds, mus = sp.symbols("k_s delta_s mu_s", positive=True)
    mu3 = sp.Symbol("mu", positive=True)
    inst23 = zero((k - delta / mu3).subs({k: ks, delta: ds, mu3: mus}) - (ks - ds / mus))
    sp_, sn = sp.Symbol("s", positive=True), sp.Symbol("s", negative=True)
    ks1, b, P = sp.symbols("k_s1 beta phi", positive=True)
    diss = all(zero(sv * (-ks1 * sp.sign(sv) * b * P) + ks1 * b * P * sp.Abs(sv)) for sv in (sp_, sn))
    return {"22": ("holds" if inst22 else "unverifiable",
                   f"condition; (22) is (2) for the s-dynamics (26): lambda -> lambda_s, theta -> theta_s (SymPy: {inst22}); "
                   f"what it gives is checked under (2) and (4)"),
            "23": ("holds" if inst23 and diss else "unverifiable",
                   f"conditions; k_s > delta_s/mu_s is (3) with k -> k_s, delta -> delta_s (27), mu -> mu_s ({inst23}); "
                   f"k_s1 > 0 with phi > 0 (Lemma 2.3) and beta > 0 makes the extra term of (26) dissipative: "
                   f"s (-k_s1 sign(s) beta phi) = -k_s1 beta phi |s| <= 0 (SymPy for s > 0 and s < 0: {diss})")}


def _examples_position(ctx):
    """Scenario position axes (k_s, delta_s, lambda_s); a default example is added if none satisfies (22)-(23)."""
    ex = [dict(lam=float(e["lambda_s"]), k=float(e["k_s"]), delta=float(e["delta_s"]), label=f"position {e['axis']}")
          for e in ctx.examples.get("position", [])]
    if not any(e["lam"] * T1f > 1 and e["k"] * float(N.mu_mp(e["lam"])) > e["delta"] for e in ex):
        ex.append(dict(lam=3.0, k=1.5, delta=0.3, label="example"))
    return ex


def check_24(ctx):
    mu3 = sp.Symbol("mu", positive=True)
    b4 = 1 / ((k - delta) * (theta - 1)) + 1 / (k * mu3 - delta)
    ks, ds, mus, ths1 = sp.symbols("k_s delta_s mu_s theta_s1", positive=True)
    ths = 1 + ths1
    b24 = 1 / ((ks - ds) * (ths - 1)) + 1 / (ks * mus - ds)
    inst = zero(b4.subs({k: ks, delta: ds, th1: ths1, mu3: mus}) - b24)
    # d|s|/dt = sign(s) s' <= -k_s h(s) + |d1' + d2| along (26) when k_s1 beta phi >= 0
    sp_, sn = sp.Symbol("s", positive=True), sp.Symbol("s", negative=True)
    H, D, K1 = sp.symbols("H D K1", real=True)
    ok_dir = True
    for sv in (sp_, sn):
        sdot = -ks * sp.sign(sv) * H + D - K1 * sp.sign(sv)
        # sign(s) s' - (-k_s H + sign(s) D - K1) == 0, and sign(s) D <= |D|, -K1 <= 0
        ok_dir = ok_dir and zero(sp.sign(sv) * sdot - (-ks * H + sp.sign(sv) * D - K1))
    lines, good = [], inst and ok_dir
    for e in _examples_position(ctx):
        l, kk, d = e["lam"], e["k"], e["delta"]
        m = float(N.mu_mp(l))
        if not (l * T1f > 1 and kk * m > d):
            lines.append(f"{e['label']}: conditions (22)-(23) violated, no bound to compare")
            continue
        b, th, _ = bound4(l, kk, d)
        w, rel, _ = N.two_precisions(lambda: N.worst_lemma21(l, kk, d, mp.inf))
        ok = w <= b
        good = good and ok
        lines.append(f"{e['label']} (lambda_s={l:g}, k_s={kk:g}, delta_s={d:.6g}): worst-case sup_s0 T_s = {w:.6g} s "
                     f"<= T_s,max = {b:.6g} s ({'ok' if ok else 'VIOLATED'})")
    d = (f"(24) is (4) with (k, delta, theta, mu) -> (k_s, delta_s, theta_s, mu_s) (SymPy: {inst}); along (26), "
         f"d|s|/dt = sign(s) s' = -k_s h(s) + sign(s)(d1' + d2) - k_s1 beta phi <= -k_s h(s) + delta_s when "
         f"k_s1 beta phi >= 0 (SymPy for s > 0, s < 0: {ok_dir}), so Lemma 2.1's comparison argument applies; valid "
         f"given phi_lambda_x1 >= 0 (Lemma 2.3, certified for lambda_x1 in the positivity range). Numerical evidence "
         f"(mpmath 30/45 digits, worst case, theta_s -> lambda_s tanh1): " + "; ".join(lines))
    st = "holds" if good else "fails"
    return {"24": (st, d),
            "thm2.1a": (st, "Theorem 2.1 a): |s| is nonincreasing (d|s|/dt <= -k_s mu_s + delta_s < 0 for s != 0 by (23)), "
                            "so s is bounded by |s(t0)|, and s = 0 within T_s,max of (24) (see (24)); needs phi_lambda_x1 > 0")}


def check_25(ctx):
    bs = sp.Symbol("beta_s", positive=True)
    thx1 = sp.Symbol("theta_x1", positive=True)
    Te1 = 2 / (bs * (thx1 - 1))
    ok_te1 = zero(sp.limit((2 / ((k - delta) * (thx1 - 1))).subs(k, bs), delta, 0) - Te1)
    bmax = sp.Symbol("beta_M", positive=True)
    # with s = 0 and |x1| <= 1: d|x1|/dt = -beta tau(|x1|) >= -(beta_M/tanh1)|x1|  (tau(x) <= x/tanh1 on (0, 1])
    y = sp.Function("y")
    sol = sp.dsolve(sp.Eq(y(tp).diff(tp), -bmax / T1 * y(tp)), y(tp), ics={y(0): 1})
    lower = sol.rhs
    pos = bool(lower.is_positive)
    d = (f"(25) contains g_inf/(2 beta_e mu_x1) with g_inf = +oo (see (10)), so it bounds nothing; and no finite bound "
         f"exists: with s = 0 (from t0 + T_s on) the x1 dynamics (30) is x1' = -beta tau(x1) with beta <= beta_M, and "
         f"tau(x) <= x/tanh1 on (0, 1] (see (9)), so by comparison |x1(t)| >= |x1(t1)| y(t - t1) with y = {lower} "
         f"(SymPy dsolve of y' = -(beta_M/tanh1) y, y(0) = 1; positive: {pos}): x1 never becomes 0 in finite time. "
         f"Counterexample: s(t0) = 0, x1(t0) = 1 (any beta_m < beta_M): x1(t) >= exp(-beta_M (t - t0)/tanh1) > 0. "
         f"The other pieces hold: T_e1 = 2/(beta_s(theta_x1 - 1)) is Lemma 2.2's T1 with k = beta_s, d = 0 ({ok_te1}); "
         f"a valid replacement is exponential convergence |x1(t)| <= exp(-beta_e mu_x1 (t - t0 - T_s - T_e1)) "
         f"(|tau(x)| >= mu|x| on |x| <= 1, see (8))")
    ft = ctx.shared.get("fixed_time")
    if ft is not None:
        T = f"T_max = {ft['T_max']:.6g} s (finite)" if ft["T_max"] is not None else "no bound (its premises fail here)"
        d += (f". Side by side: (25) = +oo for the paper's law; the fixed-time variant F1 (sigma = tau + kappa_x1 "
              f"sign|x1|^a, kappa_x1 = {ft['kappa_x1']:g}, a = {ft['a_x1']:g}; fxtsym.quadrotor.fixed_time), Theorem F: "
              f"{T} for these gains and disturbance bounds (settling certificate, "
              f"{'accepted' if ft['accepted'] else 'not accepted'} by its independent checker)")
    st = "fails" if pos and ok_te1 else "unverifiable"
    return {"25": (st, d),
            "thm2.1b": (st, "Theorem 2.1 b): boundedness of x1, x2 holds (see (29)), but 'x1 becomes zero, x1 = 0, in a "
                            "fixed time (25)' is false: x1 converges to 0 only exponentially (counterexample under (25))")}


def check_27(ctx):
    a, b = sp.symbols("a b", real=True)
    ident = zero(sp.expand((sp.Abs(a) + sp.Abs(b)) ** 2 - (a + b) ** 2 - 2 * (sp.Abs(a) * sp.Abs(b) - a * b)))
    prod = zero(sp.Abs(a * b) - sp.Abs(a) * sp.Abs(b))
    bounds = ctx.examples.get("bounds")
    extra = ""
    if bounds:
        parts = []
        for i, ax in enumerate("xyz"):
            parts.append(f"{ax}: sup|d1'+d2| <= {bounds['d_s'][i]:.6g} vs delta1_bar + delta2 = "
                         f"{bounds['d1_dot'][i] + bounds['d2'][i]:.6g}")
        extra = "; for the scenario (arb enclosures): " + ", ".join(parts) + " (27) is conservative"
    return {"27": ("holds" if ident and prod else "unverifiable",
                   f"triangle inequality: (|a| + |b|)^2 - (a + b)^2 = 2(|a||b| - ab) = 2(|ab| - ab) >= 0 (SymPy: {ident}, "
                   f"{prod}), so |d1' + d2| <= |d1'| + |d2| < delta1_bar + delta2 = delta_s" + extra)}


def check_28_30(ctx):
    x1d, ss, b, TAU = sp.symbols("x1dot s beta tau", real=True)
    sol = sp.solve(sp.Eq(ss, x1d + b * TAU), x1d)
    ok28 = len(sol) == 1 and zero(sol[0] - (-b * TAU + ss))
    ok30 = zero(sol[0].subs(ss, 0) + b * TAU)
    return {"28": ("holds" if ok28 else "unverifiable", f"derived: solving (14) for x1' gives x1' = -beta tau + s (SymPy: {ok28})"),
            "30": ("holds" if ok30 else "unverifiable",
                   f"derived: (28) with s = 0 (which holds from t0 + T_s on by (24)): x1' = -beta tau (SymPy: {ok30}); "
                   f"beta(t) >= beta_m by (15)-(16)")}


def check_29(ctx):
    a = sp.Symbol("a", positive=True)                  # |x1|
    b, bmin, bs_, s, TA = sp.symbols("beta beta_m b_s s tau_a", real=True)
    ok = True
    for sig in (1, -1):
        x1 = sig * a
        tau_x1 = sig * TA                               # tau odd, tau(a) = TA > 0
        Vdot = 2 * x1 * (-b * tau_x1 + s)               # V = x1^2 along (28)
        bound = -2 * bmin * TA * a + 2 * a * bs_
        # Vdot - bound = -2 (beta - beta_m) a tau(a) + 2 a (sigma s - b_s): both terms <= 0
        ok = ok and zero(sp.expand(Vdot - bound - (-2 * (b - bmin) * a * TA + 2 * a * (sig * s - bs_))))
    # numerical spot check of the inequality with the real tau (lambda_x1 = 3)
    import random
    rnd = random.Random(29)
    worst = -math.inf
    with mp.workdps(30):
        for _ in range(300):
            xv = mp.mpf(rnd.uniform(-20, 20))
            bmv = mp.mpf(rnd.uniform(0.1, 3))
            bv = bmv + mp.mpf(rnd.uniform(0, 3))
            bsv = mp.mpf(rnd.uniform(0, 5))
            sv = bsv * mp.mpf(rnd.uniform(-1, 1))
            tv = N.tau_mp(abs(xv), 3) * mp.sign(xv)
            lhs = 2 * xv * (-bv * tv + sv)
            rhs = -2 * bmv * abs(tv) * abs(xv) + 2 * abs(xv) * bsv
            worst = max(worst, float(lhs - rhs))
    # |tau| increasing for |x| >= 1 (c >= 0): each term of phi is positive there
    z = sp.Symbol("z", nonnegative=True)
    aa = 1 + z
    terms_pos = bool(sp.log(aa).is_nonnegative) and bool(sp.tanh(aa**2).is_positive) and bool((1 / sp.cosh(aa**2) ** 2).is_positive)
    st = "holds" if ok and worst <= 0 and terms_pos else "unverifiable"
    return {"29": (st, f"derived inequality: V = x1^2, V' = 2 x1 x1' = 2 x1 (-beta tau + s); with x1 tau(x1) = |x1||tau| "
                       f"(tau odd, x tau > 0, see (6)), V' - (right side of (29)) = -2(beta - beta_m)|x1||tau| + "
                       f"2|x1|(sign(x1) s - b_s) (SymPy for both signs: {ok}), and both terms are <= 0 for beta >= beta_m, "
                       f"|s| <= b_s; spot check with the real tau (lambda = 3, 300 random points, mpmath): max of V' - bound = "
                       f"{worst:.3g} <= 0. The proof's 'tau increasing for |x1| >= 1': for c >= 0 and |x| >= 1 every term "
                       f"of phi = d tau/dx is positive (ln|x| >= 0, tanh, sech^2 > 0: {terms_pos})")}


CHECKS = [
    (("12", "13", "18"), check_12_13_18),
    (("14",), check_14),
    (("15", "16"), check_15_16),
    (("17",), check_17),
    (("19",), check_19),
    (("20", "26"), check_20_26),
    (("21",), check_21),
    (("22", "23"), check_22_23),
    (("24", "thm2.1a"), check_24),
    (("25", "thm2.1b"), check_25),
    (("27",), check_27),
    (("28", "30"), check_28_30),
    (("29",), check_29),
]
