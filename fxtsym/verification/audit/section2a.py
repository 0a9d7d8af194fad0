r"""Audit of Section II.A: equations (1)-(11), the constants s_m, mu, g_inf and Lemmas 2.1-2.3.

Notation: ``x > 0`` (the negative axis follows from the parity checks), ``T1 = tanh(1)``,
``c = lambda - 1/T1``, theta = 1 + theta1 with theta1 > 0 (the lemmas' theta > 1).
"""
from __future__ import annotations

import math

import mpmath as mp
import sympy as sp
from flint import arb

from . import numeric as N
from ...core import scalar as S
from .registry import fnum, zero

x = sp.Symbol("x", positive=True)
lam = sp.Symbol("lambda", positive=True)
k = sp.Symbol("k", positive=True)
delta = sp.Symbol("delta", positive=True)
th1 = sp.Symbol("theta1", positive=True)
theta = 1 + th1
T1 = sp.tanh(1)
T1f = math.tanh(1.0)


# ------------------------------------------------------------------------------------------------
# printed forms
# ------------------------------------------------------------------------------------------------

def printed5_literal(z, l):
    """(5) exactly as extracted: sign(x) tanh(|x|^1/2)/tanh1 |x|^1/2 (1 - 2^(tanh(x^2)/tanh1)) |x|^(lambda tanh x^2)."""
    a = sp.Abs(z)
    return (sp.sign(z) * sp.tanh(sp.sqrt(a)) / T1 * sp.sqrt(a) * (1 - 2 ** (sp.tanh(z**2) / T1))
            * a ** (l * sp.tanh(z**2)))


def exponent5(z, l):
    """The exponent of |x| in the reconstruction of (5): 1/2 (1 - 2 tanh(x^2)/tanh 1) + lambda tanh(x^2)."""
    return sp.Rational(1, 2) * (1 - 2 * sp.tanh(z**2) / T1) + l * sp.tanh(z**2)


def reconstructed5(z, l):
    a = sp.Abs(z)
    return sp.sign(z) * sp.tanh(sp.sqrt(a)) / T1 * a ** exponent5(z, l)


def printed11(z, l, tau):
    """(11) as printed, with tau given."""
    a = sp.Abs(z)
    return (tau / (2 * z)
            + a ** (((l * T1 - 1) / T1) * sp.tanh(z**2)) / (2 * T1 * sp.cosh(sp.sqrt(a)) ** 2)
            + tau * (l * T1 - 1) * (2 * z**2 * sp.log(a) + sp.tanh(z**2) * sp.cosh(z**2) ** 2)
            / (z * T1 * sp.cosh(z**2) ** 2))


def _s_m_bracket(steps=52):
    """A proved bracket [lo, hi] of s_m: G(lo) < 0 < G(hi) in arb, G(x) = 2 ln x + sinh(2x^2)/(2x^2)."""
    G = lambda v: 2 * arb(v).log() + (2 * arb(v) ** 2).sinh() / (2 * arb(v) ** 2)
    lo, hi = 0.5, 0.7
    assert G(lo) < 0 and G(hi) > 0
    for _ in range(steps):
        m = 0.5 * (lo + hi)
        g = G(m)
        if g < 0:
            lo = m
        elif g > 0:
            hi = m
        else:
            break
    return lo, hi, G


# ------------------------------------------------------------------------------------------------
# checks
# ------------------------------------------------------------------------------------------------

def check_1(ctx):
    code = S.sig(x, lam)
    printed = sp.sign(x) * sp.Abs(x) ** (lam * sp.tanh(x**2))
    same = zero(code - printed)
    lim = sp.limit(S.h(x, lam), x, 0, "+")
    ok = same and lim == 1
    return {"1": ("holds" if ok else "unverifiable",
                  f"model definition; checked: fxtsym.core.scalar.sig equals the printed right-hand side "
                  f"sign(x)|x|^(lambda tanh x^2) (SymPy, zero residual: {same}); lim_(x->0+) |x|^(lambda tanh x^2) = "
                  f"{lim} (SymPy limit, symbolic lambda), so the right side is odd, jumps from -k to k at x = 0 "
                  f"and is continuous elsewhere: (1) is a sliding-mode system (solutions in Filippov's sense; "
                  f"k > delta makes x = 0 a sliding equilibrium)")}


def check_2(ctx):
    y = sp.Symbol("y", real=True)
    dt = sp.diff(sp.tanh(y), y)
    mono = zero(dt - (1 - sp.tanh(y) ** 2)) and bool(sp.sech(y) ** 2 > 0)
    I = sp.integrate(x ** (-theta), (x, 1, sp.oo))
    ok = mono and zero(I - 1 / (theta - 1))
    return {"2": ("holds" if ok else "unverifiable",
                  f"condition; checked what it is used for: d tanh(y)/dy = sech^2 y > 0 (SymPy), so for |x| >= 1 "
                  f"lambda tanh(x^2) >= lambda tanh(1) > theta and |x|^(lambda tanh x^2) >= |x|^theta; "
                  f"integral_1^oo x^(-theta) dx = {sp.simplify(I)} (SymPy, theta = 1 + theta1, theta1 > 0), finite "
                  f"exactly because theta > 1 - this is the first term of (4). (2) with some theta > 1 is "
                  f"satisfiable iff lambda > 1/tanh(1) = {fnum(1 / T1f)}")}


def check_3_sm_mu(ctx):
    # d/dx [tanh(x^2) ln x] * x cosh^2(x^2) = F(x) = 2 x^2 ln x + tanh(x^2) cosh^2(x^2)
    F = 2 * x**2 * sp.log(x) + sp.tanh(x**2) * sp.cosh(x**2) ** 2
    dexp = sp.diff(sp.tanh(x**2) * sp.log(x), x)
    id1 = zero(sp.expand(dexp * x * sp.cosh(x**2) ** 2) - F)
    # F = x^2 G, G = 2 ln x + sinh(2 x^2)/(2 x^2), G strictly increasing
    G = 2 * sp.log(x) + sp.sinh(2 * x**2) / (2 * x**2)
    id2 = zero(sp.expand((F - x**2 * G).rewrite(sp.exp)))
    u = sp.Symbol("u", positive=True)
    dsinhc = sp.diff(sp.sinh(u) / u, u)
    num = sp.simplify(dsinhc * u**2)                         # u cosh u - sinh u
    id3 = zero(num - (u * sp.cosh(u) - sp.sinh(u))) and zero(sp.diff(num, u) - u * sp.sinh(u)) and num.subs(u, 0) == 0
    lo, hi, Garb = _s_m_bracket()
    sm, rel, _ = N.two_precisions(N.s_m_mp)
    printed = 0.5829
    printed_below = bool(Garb(printed) < 0)
    proofs = id1 and id2 and id3
    # mu < 1 for every lambda > 0: s_m < 1 and lambda tanh(s_m^2) > 0
    sm_lt_1 = hi < 1.0
    with mp.workdps(30):
        mu3 = N.mu_mp(3)
        mu3_printed = mp.mpf(printed) ** (3 * mp.tanh(mp.mpf(printed) ** 2))
    mu3f, relmu, _ = N.two_precisions(lambda: N.mu_mp(3))
    out = {}
    out["s_m"] = ("corrected" if proofs and printed_below and not (lo <= printed <= hi) else "unverifiable",
                  f"printed s_m ~ 0.5829; the root of 2x^2 ln x + tanh(x^2)cosh^2(x^2) = 0 is "
                  f"s_m = {mp.nstr(mp.mpf(sm), 15)} (mpmath at 30 and 45 digits agree to {rel:.1e}), proved "
                  f"in [{lo!r}, {hi!r}] by arb sign changes of G(x) = 2 ln x + sinh(2x^2)/(2x^2); uniqueness: "
                  f"F = x^2 G (SymPy) and G is strictly increasing (2/x > 0, and d/du sinh(u)/u = "
                  f"(u cosh u - sinh u)/u^2 > 0 since (u cosh u - sinh u)' = u sinh u > 0, SymPy). "
                  f"G(0.5829) < 0 (arb: {printed_below}), so the printed value is below the root; it is "
                  f"wrong in the 4th digit (relative error {abs(printed - sm) / sm:.2e}); corrected value 0.583081 "
                  f"(6 digits). Impact: mu(3) from the printed s_m is {mp.nstr(mu3_printed, 12)} vs the true minimum "
                  f"{mp.nstr(mu3, 12)} (larger, i.e. on the unsafe side, by {mp.nstr(mu3_printed - mu3, 3)})")
    out["mu"] = ("holds" if proofs and sm_lt_1 else "unverifiable",
                 f"mu = s_m^(lambda tanh(s_m^2)) < 1 for every lambda > 0, because s_m < {hi!r} < 1 (arb) and "
                 f"lambda tanh(s_m^2) > 0; and mu = min over x != 0 of |x|^(lambda tanh x^2): d/dx [tanh(x^2) ln x] = "
                 f"F(x)/(x cosh^2 x^2) (SymPy) has the sign of G, negative on (0, s_m), positive after, and the "
                 f"function is even. Example mu(3) = {mu3f:.15g} (30/45 digits agree to {relmu:.1e})")
    out["3"] = ("holds" if proofs and sm_lt_1 else "unverifiable",
                "condition; checked: mu < 1 (see 'mu'), hence delta/mu > delta and k > delta/mu implies k > delta; "
                "mu is the minimum of |x|^(lambda tanh x^2), so k > delta/mu gives k|x|^(lambda tanh x^2) - delta >= "
                "k mu - delta > 0 for every x (used for the second term of (4)); s_m as printed is corrected "
                "(see 's_m')")
    return out


def _examples21(ctx):
    """(lambda, k, delta, label) examples for Lemma 2.1 / (4): delta chosen to satisfy (3) with margin."""
    ex = []
    for l, kk, frac in ((3.0, 1.5, 0.5), (3.0, 1.5, 0.9), (1.5, 2.0, 0.5), (8.0, 1.0, 0.5)):
        m = float(N.mu_mp(l))
        ex.append((l, kk, frac * kk * m, f"lambda={l:g}, k={kk:g}, delta={frac:g} k mu"))
    return ex


def bound4(l, kk, d):
    """(4) at theta -> lambda tanh(1) (the sup of admissible theta, where the bound is smallest)."""
    m = float(N.mu_mp(l))
    th = l * T1f
    return 1 / ((kk - d) * (th - 1)) + 1 / (kk * m - d), th, m


def _settling_evidence_21(l, kk, d, x0s=(0.5, 1, 2, 10, 1e3, 1e10, 1e100)):
    """(bound (4), theta, mu, worst case from x0 = oo with its 30/45-digit difference, worst cases from x0s)."""
    b, th, m = bound4(l, kk, d)
    worst_inf, rel, _ = N.two_precisions(lambda: N.worst_lemma21(l, kk, d, mp.inf))
    finite = [N.two_precisions(lambda x0=x0: N.worst_lemma21(l, kk, d, x0))[0] for x0 in x0s]
    return b, th, m, worst_inf, rel, finite


def check_4(ctx):
    # symbolic pieces of the proof
    I1 = sp.integrate(1 / ((k - delta) * x**theta), (x, 1, sp.oo))
    ok1 = zero(I1 - 1 / ((k - delta) * (theta - 1)))
    mu_s = sp.Symbol("mu", positive=True)
    I2 = sp.integrate(1 / (k * mu_s - delta), (x, 0, 1))
    ok2 = zero(I2 - 1 / (k * mu_s - delta))
    # k x^theta - delta >= (k - delta) x^theta for x >= 1:  difference = delta (x^theta - 1) >= 0
    ok3 = zero(sp.expand((k * x**theta - delta) - (k - delta) * x**theta - delta * (x**theta - 1)))
    lines, all_ok = [], ok1 and ok2 and ok3
    for j, (l, kk, d, label) in enumerate(_examples21(ctx)):
        b, th, m, w, rel, finite = _settling_evidence_21(l, kk, d, (0.5, 1, 2, 10, 1e3, 1e10, 1e100) if j == 0 else (1,))
        good = max(finite) <= w <= b
        all_ok = all_ok and good
        lines.append(f"{label}: worst-case sup_x0 T = {w:.10g} s <= bound (4) = {b:.10g} s ({'ok' if good else 'VIOLATED'})")
    # ODE cross-check of the quadrature formula for the first example
    l, kk, d, _ = _examples21(ctx)[0]
    ode = []
    for x0 in (0.5, 2.0, 10.0, 100.0):
        tq = N.two_precisions(lambda: N.worst_lemma21(l, kk, d, x0))[0]
        to = N.ode_settling_time(l, kk, d * (1 - 1e-9), x0)
        ode.append(abs(to - tq) / tq)
    ode_ok = max(ode) < 1e-6
    all_ok = all_ok and ode_ok
    detail = (f"proof by comparison: with V = |x|, D+V <= -k h(V) + delta, h(x) = |x|^(lambda tanh x^2); "
              f"T(x0) <= integral_0^|x0| dx/(k h - delta); h >= mu on [0,1] (see 'mu') and h >= x^theta, "
              f"k x^theta - delta >= (k - delta) x^theta on [1, oo) (SymPy: {ok3}); integral_1^oo dx/((k-delta)x^theta) = "
              f"1/((k-delta)(theta-1)) ({ok1}) and integral_0^1 dx/(k mu - delta) = 1/(k mu - delta) ({ok2}) (SymPy), "
              f"which is (4). Numerical evidence (mpmath quadrature of the worst case d = delta sign(x), 30/45 digits, "
              f"x0 in {{0.5, 1, 2, 10, 1e3, 1e10, 1e100, oo}} for the first example, {{1, oo}} for the others; the worst "
              f"case is increasing in x0, so x0 = oo is the sup): " + "; ".join(lines)
              + f"; SciPy DOP853 simulations of x' = -k sig(x) + delta(1-1e-9) sign(x) with event detection from "
              f"x0 = 0.5, 2, 10, 100 agree with the quadrature to {max(ode):.1e} (relative)")
    st = "holds" if all_ok else "fails"
    return {"4": (st, detail),
            "lemma2.1_fixed_time": (st, "global fixed-time stability of (1): the worst-case settling time "
                                        "sup_x0 T(x0) = integral_0^oo dx/(k h(x) - delta) is finite and bounded by (4) "
                                        "independently of x0 (proof and numbers under (4)); x = 0 is then kept "
                                        "because k > delta (Filippov sliding)")}


def check_5_11(ctx):
    lit = printed5_literal(x, lam)
    lit1 = sp.simplify(lit.subs(x, 1))
    w = sp.tanh(x**2) / T1
    w_pos = bool(w.is_positive)
    with mp.workdps(30):
        dl = sp.diff(lit, x)
        res_lit = sp.N((dl - printed11(x, lam, lit)).subs({x: sp.Rational(1, 2), lam: 3}), 30)
    rec = reconstructed5(x, lam)
    code_same = zero(S.tau(x, lam) - rec)
    E = exponent5(x, lam)
    resid = (sp.diff(rec, x) - printed11(x, lam, rec)) / x**E
    deriv_ok = zero(resid)
    odd = zero(reconstructed5(-x, lam) + rec)
    even11 = zero(printed11(-x, lam, reconstructed5(-x, lam)) - printed11(x, lam, rec))
    norm = sp.simplify(reconstructed5(sp.Integer(1), lam)) == 1 and sp.simplify(reconstructed5(sp.Integer(-1), lam)) == -1
    phi_code = zero(S.phi(x, lam) - printed11(x, lam, S.tau(x, lam)))
    ok5 = deriv_ok and odd and even11 and norm
    out = {}
    out["5"] = ("corrected" if ok5 and lit1 == -1 and code_same else "unverifiable",
                f"printed (extracted): sign(x) tanh(|x|^1/2)/tanh1 |x|^1/2 (1 - 2^(tanh(x^2)/tanh1)) |x|^(lambda tanh x^2) "
                f"is garbled: read literally it gives tau(1) = {lit1} (SymPy) and, since 2^(tanh(x^2)/tanh1) > 1 "
                f"(exponent positive: {w_pos}), x tau(x) < 0 for all x != 0, so (6) would be unstable; its derivative is "
                f"not (11) (residual at x = 1/2, lambda = 3: {sp.N(res_lit, 8)}). Corrected: tau = sign(x) "
                f"tanh(|x|^1/2)/tanh1 |x|^(1/2 (1 - 2 tanh(x^2)/tanh1) + lambda tanh(x^2)) (the factor was the "
                f"exponent). Proof: d tau/dx - (11) = 0 identically for x > 0 (SymPy, exact: {deriv_ok}); tau is odd "
                f"({odd}) and (11) even ({even11}), so also for x < 0; tau(+-1) = +-1 ({norm}); fxtsym.core.scalar.tau "
                f"is this expression ({code_same})")
    out["11"] = ("holds" if deriv_ok and even11 and phi_code else "unverifiable",
                 f"(11) is exactly d tau/dx of the corrected (5) for x != 0 (SymPy: residual 0 for x > 0, parity for "
                 f"x < 0); fxtsym.core.scalar.phi equals the printed (11) ({phi_code}); at x = 0 the printed formula "
                 f"is 0/0 and ln 0, see lemma2.3a")
    ctx.shared["tau_derivative_is_phi"] = deriv_ok and even11
    return out


def check_6(ctx):
    tox = S.tau_over_x(x, lam)
    pos = bool((sp.tanh(sp.sqrt(x)) / sp.sqrt(x)).is_positive) and bool((x ** ((lam - 1 / T1) * sp.tanh(x**2))).is_positive)
    same = zero(S.tau(x, lam) / x - tox)
    odd = zero(S.tau(-x, lam) + S.tau(x, lam))
    lim = sp.limit(S.tau(x, lam), x, 0, "+")
    ok = pos and same and odd and lim == 0
    return {"6": ("holds" if ok else "unverifiable",
                  f"model definition; checked: tau is odd (SymPy: {odd}), tau(x)/x = tanh(r)/r x^(c tanh x^2)/tanh1 "
                  f"(r = |x|^1/2, c = lambda - 1/tanh1; {same}) is a product of positive factors ({pos}), so x tau(x) > 0 "
                  f"for x != 0 and -k tau(x) is restoring; lim_(x->0) tau = {lim} (continuous; tau is C^1 with "
                  f"tau'(0) = 1/tanh1, see lemma2.2_tau_dot)")}


def _tanhc_facts():
    """tanh(r)/r is decreasing (so >= tanh 1 on (0,1]) and tanh r <= r, both by SymPy derivatives."""
    r = sp.Symbol("r", positive=True)
    d = sp.diff(sp.tanh(r) / r, r) * r**2                              # r sech^2 r - tanh r
    f1 = zero(sp.expand((d - (2 * r - sp.sinh(2 * r)) / (2 * sp.cosh(r) ** 2)).rewrite(sp.exp)))
    g = 2 * r - sp.sinh(2 * r)                                        # g(0) = 0, g' = 2 - 2 cosh 2r < 0
    f2 = g.subs(r, 0) == 0 and zero(sp.diff(g, r) - (2 - 2 * sp.cosh(2 * r)))
    h = r - sp.tanh(r)                                                # h(0) = 0, h' = tanh^2 r >= 0
    f3 = h.subs(r, 0) == 0 and zero(sp.diff(h, r) - sp.tanh(r) ** 2)
    return f1 and f2 and f3


def _examples22(ctx):
    """Scenario attitude axes that satisfy (7) and (8) with delta > 0 (else one default example)."""
    ex = [dict(lam=float(e["lambda"]), k=float(e["k"]), delta=float(e["delta"]), label=f"attitude {e['axis']}")
          for e in ctx.examples.get("attitude", [])
          if e["delta"] > 0 and 2 * (e["lambda"] * T1f - 1) > 1 and e["k"] * float(N.mu_mp(e["lambda"])) > 2 * e["delta"]]
    if not ex:
        ex = [dict(lam=3.0, k=45.0, delta=3.55, label="example")]
    return ex


def check_7_T1(ctx):
    c = sp.Symbol("c", nonnegative=True)
    l_c = c + 1 / T1
    Ex = exponent5(x, l_c)
    ok_e = zero(sp.expand(Ex - (sp.Rational(1, 2) + c * sp.tanh(x**2))))
    # at |x| >= 1: exponent >= 1/2 + c tanh 1 = lambda tanh1 - 1/2 >= (theta + 1)/2 under (7)
    ok_lb = zero(sp.expand(sp.Rational(1, 2) + c * T1 - (l_c * T1 - sp.Rational(1, 2))))
    lhs7 = (theta / 2 + 1) / T1                                       # (7) at equality
    ok_7 = zero(sp.expand(lhs7 * T1 - sp.Rational(1, 2) - (theta + 1) / 2))
    I = sp.integrate(1 / ((k - delta) * x ** ((theta + 1) / 2)), (x, 1, sp.oo))
    ok_I = zero(I - 2 / ((k - delta) * (theta - 1)))
    proofs = ok_e and ok_lb and ok_7 and ok_I
    lines, good = [], proofs
    for e in _examples22(ctx):
        l, kk, d = e["lam"], e["k"], e["delta"]
        th = 2 * (l * T1f - 1)
        if not th > 1 or not kk > d:
            continue
        b = 2 / ((kk - d) * (th - 1))
        w, rel, _ = N.two_precisions(lambda: N.worst_lemma22_T1(l, kk, d, mp.inf))
        ok = w <= b
        good = good and ok
        lines.append(f"{e['label']} (lambda={l:g}, k={kk:g}, delta={d:.6g}): worst case from |x0| = oo to 1 "
                     f"{w:.6g} s <= T1 bound {b:.6g} s ({'ok' if ok else 'VIOLATED'})")
    d7 = (f"condition; checked what it gives: the exponent of |x| in tau is 1/2 + c tanh(x^2) (SymPy: {ok_e}), "
          f">= 1/2 + c tanh1 = lambda tanh1 - 1/2 for |x| >= 1 ({ok_lb}), and (7) makes this >= (theta+1)/2 ({ok_7}); "
          f"with tanh(|x|^1/2) >= tanh1 there, |tau| >= |x|^((theta+1)/2). (7) with some theta > 1 is satisfiable "
          f"iff lambda > 1.5/tanh1 = {fnum(1.5 / T1f)}; it imposes no upper bound on lambda (caveat: see lemma2.3b)")
    dT1 = (f"T1 <= 2/((k-delta)(theta-1)): with |tau| >= |x|^((theta+1)/2) on |x| >= 1 and k|tau| - delta >= "
           f"(k-delta)|x|^((theta+1)/2), integral_1^oo dx/((k-delta) x^((theta+1)/2)) = 2/((k-delta)(theta-1)) "
           f"(SymPy: {ok_I}). Numerical evidence (mpmath 30/45 digits, worst case d = delta sign(x), theta -> "
           f"2(lambda tanh1 - 1)): " + ("; ".join(lines) if lines else "no example"))
    return {"7": ("holds" if ok_e and ok_lb and ok_7 else "unverifiable", d7),
            "lemma2.2_T1": ("holds" if good else "fails", dT1)}


def check_8_T2(ctx):
    facts = _tanhc_facts()
    ex = _examples22(ctx)[0]
    l, kk, d = ex["lam"], ex["k"], ex["delta"]
    m = float(N.mu_mp(l))
    a_sym = sp.Symbol("a", positive=True)
    mu_s = sp.Symbol("mu", positive=True)
    I = sp.integrate(2 / (k * mu_s * x), (x, a_sym, 1))
    ok_I = zero(I - (-2 * sp.log(a_sym) / (k * mu_s)))
    # tau(x)/x >= mu on (0, 1]: evidence on a grid (the proof is the inequality chain)
    with mp.workdps(30):
        grid = [mp.mpf(i) / 400 for i in range(1, 401)]
        ratio = min(N.tau_mp(t, l) / t for t in grid) / N.mu_mp(l)
    # the corrected statement: a >= 2 delta/(k mu)
    a0 = 2 * d / (kk * m)
    lines = []
    good = facts and ok_I and ratio >= 1
    for a in (a0, 0.5 * (a0 + 1)):
        if not a < 1:
            continue
        w, rel, _ = N.two_precisions(lambda a=a: N.worst_lemma22_T2(l, kk, d, a))
        b = 2 * abs(math.log(a)) / (kk * m)
        good = good and w <= b
        lines.append(f"a = {a:.6g}: worst case {w:.6g} s <= 2|ln a|/(k mu) = {b:.6g} s")
    # counterexample to the printed "arbitrarily small a <= 2 delta/(k mu)"
    xs, _, _ = N.two_precisions(lambda: N.equilibrium_22(l, kk, d))
    a_bad = xs / 2
    cex = a_bad < a0
    d8 = (f"condition; checked: |tau(x)| >= mu|x| on |x| <= 1 for c = lambda - 1/tanh1 >= 0: tanh(r)/r is "
          f"decreasing (so >= tanh1 for r <= 1) and x^(c tanh x^2) >= mu(c) >= mu(lambda) (s_m < 1, c < lambda) "
          f"(SymPy derivative facts: {facts}; mpmath grid min of tau(x)/(mu x) on (0,1] = {float(ratio):.6g} >= 1); "
          f"so k|tau| - delta > 0 for |x| > delta/(k mu), and (8) k > 2 delta/mu is exactly 2 delta/(k mu) < 1")
    dT2 = (f"printed: ultimately |x| <= a for an 'arbitrary small' a satisfying a <= 2 delta/(k mu), in T2 <= 2|ln a|/(k mu). "
           f"Fails as printed: for {ex['label']} (lambda={l:g}, k={kk:g}, delta={d:.6g}) the worst case d -> delta sign(x) "
           f"has the equilibrium x* = {xs:.10g} (k tau(x*) = delta, mpmath 30/45 digits), so a = x*/2 = {a_bad:.6g} "
           f"(< 2 delta/(k mu) = {a0:.6g}: {cex}) is never reached from |x0| >= x*: T2 = oo. Corrected: for "
           f"2 delta/(k mu) <= a < 1, T2 <= 2|ln a|/(k mu): on a <= |x| <= 1, k|tau| - delta >= k mu|x| - delta >= "
           f"k mu |x|/2, and integral_a^1 2 dx/(k mu x) = -2 ln(a)/(k mu) (SymPy: {ok_I}). Numerical evidence "
           f"(mpmath, 30/45 digits): " + "; ".join(lines))
    return {"8": ("holds" if facts and ratio >= 1 else "unverifiable", d8),
            "lemma2.2_T2": ("corrected" if good and cex else "unverifiable", dT2)}


def check_tau_dot(ctx):
    l0 = sp.limit(S.tau(x, lam) / x, x, 0, "+")
    p0 = sp.limit(S.phi(x, lam), x, 0, "+")
    ok = l0 == 1 / T1 and p0 == 1 / T1
    return {"lemma2.2_tau_dot": ("holds" if ok else "unverifiable",
                                 f"d tau(x(t))/dt = phi(x) x' (chain rule, phi = d tau/dx, see (11)); at x = 0 the "
                                 f"difference quotient tau(x)/x -> {l0} from both sides (SymPy limit, tau odd) and "
                                 f"phi -> {p0}, so tau is C^1 with tau'(0) = 1/tanh1; tau_dot(0, x', lambda) = x'/tanh1 "
                                 f"exists for every x' and tau_dot(0, 0, lambda) = 0")}


def check_9(ctx):
    facts = _tanhc_facts()
    l0 = sp.limit(S.tau(x, lam) / x, x, 0, "+")
    eps = sp.Symbol("epsilon", positive=True)
    I = sp.integrate(T1 / (k * x), (x, eps, 1))
    lim = sp.limit(I, eps, 0, "+")
    ev = []
    for e in (1e-10, 1e-20):
        v, rel, _ = N.two_precisions(lambda e=e: N.inv_tau_integral(3, e))
        ev.append(f"eps = {e:g}: {v:.8g} >= tanh1 ln(1/eps) = {T1f * math.log(1 / e):.8g}")
    ok = facts and l0 == 1 / T1 and lim == sp.oo
    d = (f"(9) needs g_inf, which is infinite (see (10)), so (9) gives no finite time; and no finite bound exists: "
         f"for 0 < x <= 1 and c >= 0, tau(x) <= x/tanh1 (tanh r <= r and x^(c tanh x^2) <= 1; SymPy derivative facts: "
         f"{facts}); tau(x)/x -> {l0} (SymPy limit), tau is C^1, so with d = 0 the solution is unique and "
         f"|x(t)| >= |x(t1)| exp(-k (t - t1)/tanh1) > 0 for all t: x never reaches 0 in finite time "
         f"(exponential, not fixed-time convergence). The time from 1 to eps is >= (tanh1/k) ln(1/eps) -> {lim} "
         f"(SymPy). Counterexample: lambda = 3, k = 1, x0 = 1, d = 0: x(t) >= exp(-t/tanh1) > 0 for every t. "
         f"mpmath (k = 1, lambda = 3): " + "; ".join(ev))
    st = "fails" if ok else "unverifiable"
    return {"9": (st, d),
            "lemma2.2_fixed_time": (st, "Lemma 2.2's 'fixed-time stable with T_max (9) if d = 0 after T1' is false "
                                        "for the corrected (5): tau is linear at 0 (tau(x)/x -> 1/tanh1), so x' = -k tau(x) "
                                        "converges only exponentially (proof and counterexample under (9))")}


def check_10(ctx):
    i = sp.Symbol("i", positive=True, integer=True)
    g = (2 ** (1 / 2 ** (i + 1)) - 1) * 2 ** (i + 1) / 2 ** (i / 2 ** (i + 1))
    lim = sp.limit(g, i, sp.oo)
    ok = zero(lim - sp.log(2))
    with mp.workdps(30):
        vals = [N.g_term_mp(j) for j in (1, 2, 5, 10, 50)]
        partial = mp.fsum(N.g_term_mp(j) for j in range(1, 201))
    vs = ", ".join(f"g({j}) = {mp.nstr(v, 10)}" for j, v in zip((1, 2, 5, 10, 50), vals))
    d = (f"g(i) -> {lim} = {float(mp.log(2)):.12g} as i -> oo (SymPy limit), not 0, so by the term test the series "
         f"sum g(i) diverges; the terms are positive, so g_inf = +oo. {vs}; partial sum of 200 terms = "
         f"{mp.nstr(partial, 10)} (~ 200 ln 2)")
    st = "fails" if ok else "unverifiable"
    return {"10": (st, "claims g_inf is a finite value; " + d), "g_inf": (st, "computed value: g_inf = +oo. " + d)}


def check_lemma23(ctx):
    p0p = sp.limit(S.phi(x, lam), x, 0, "+")
    y = sp.Symbol("y", negative=True)
    p0m = sp.limit(S.phi(y, lam), y, 0, "-")
    at0 = printed11(sp.Symbol("z", real=True), lam, S.tau(sp.Symbol("z", real=True), lam)).subs(sp.Symbol("z", real=True), 0)
    ok_a = p0p == 1 / T1 and p0m == 1 / T1
    out = {"lemma2.3a": ("holds" if ok_a else "unverifiable",
                         f"as a continuous extension: the printed (11) is undefined at x = 0 (SymPy evaluates it to "
                         f"{at0}: tau/(2x) is 0/0 and ln|x| diverges), but lim_(x->0+) phi = {p0p} and lim_(x->0-) phi "
                         f"= {p0m} (SymPy limits, symbolic lambda), so phi(0) := 1/tanh1 removes the singularity; "
                         f"phi is finite and continuous on R (it is what fxtsym.core.scalar.phi evaluates)")}
    cert = ctx.certificate()
    dr = ctx.design_range()
    from ..certificate import certify_phi, check_certificate
    from ..positivity_brackets import positivity_range
    lo_b, hi_b = ctx.once("positivity_range", lambda: positivity_range(6))
    c3 = cert if float(cert.lam) == 3.0 else ctx.once("cert3", lambda: certify_phi(3.0))
    c9 = ctx.once("cert9", lambda: certify_phi(9.0, with_min=False))
    ok3 = c3.positive and check_certificate(c3.to_dict())
    ok9 = (not c9.positive) and c9.status == "counterexample" and check_certificate(c9.to_dict())
    mid = c3.regions["middle"]
    out["lemma2.3b"] = ("holds" if ok3 and ok9 else "unverifiable",
                        f"'with a proper choice of lambda, phi > 0 on R' holds: lambda = 3 is proved by an arb certificate "
                        f"({mid['boxes']} boxes, smallest lower bound {mid['min_lower_bound']:.6g}, near-0 and tail lemmas; "
                        f"re-checked by the independent checker: {ok3}). Exact set: phi_lambda > 0 on R iff lambda in "
                        f"[1/tanh1 - 1/2, lambda_hi), 1/tanh1 - 1/2 = 0.8130352855 included, lambda_hi = "
                        f"{hi_b.lam_star[:14]} proved in [{hi_b.lo!r}, {hi_b.hi!r}] (lower end proved in "
                        f"[{lo_b.lo!r}, {lo_b.hi!r}]). Caveat: (7) and (17) impose no upper bound, so lambda_x1 >= "
                        f"{hi_b.hi:.8g} is allowed by the paper but breaks phi > 0 (e.g. lambda = 9: {c9.claim()}, "
                        f"re-checked: {ok9}); combined with (7) the "
                        f"admissible design range is ({dr['condition_7_lower_exclusive']:.10g}, lambda_hi)")
    return out


CHECKS = [
    (("1",), check_1),
    (("2",), check_2),
    (("3", "s_m", "mu"), check_3_sm_mu),
    (("4", "lemma2.1_fixed_time"), check_4),
    (("5", "11"), check_5_11),
    (("6",), check_6),
    (("7", "lemma2.2_T1"), check_7_T1),
    (("8", "lemma2.2_T2"), check_8_T2),
    (("lemma2.2_tau_dot",), check_tau_dot),
    (("9", "lemma2.2_fixed_time"), check_9),
    (("10", "g_inf"), check_10),
    (("lemma2.3a", "lemma2.3b"), check_lemma23),
]
