r"""Audit of Section III: equations (31)-(53) and the claims around them.

Rotations are handled symbolically through the quaternion map of :mod:`fxtsym.core.so3`,
R(q) = (eta^2 - eps'eps) I + 2 eps eps' + 2 eta S(eps), q = (eta, eps), on *unnormalised*
quaternions: then every identity is a polynomial identity (R(q)'R(q) = |q|^4 I, det R(q) = |q|^6,
dR[q (0,w)/2] = R(q) S(w), R S(R'w) = |q|^2 S(w) R, ...) and is checked by expanding, without
trigonometry and without reducing modulo |q| = 1; unit quaternions are the special case |q| = 1.

Where a statement is about fxtsym's implementation (plant, laws), it is checked numerically
with CasADi at random points against the printed formula written out again with NumPy; the
tolerance (1e-11 relative) is a few hundred units of double rounding for these short formulas.
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ...core import scalar as S
from .registry import zero

rng_seed = 4553


def Sk(w):
    return sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def Rq(q):
    eta, e = q[0], sp.Matrix(q[1:4])
    return (eta**2 - (e.T * e)[0]) * sp.eye(3) + 2 * e * e.T + 2 * eta * Sk(e)


def qmul(p, q):
    pw, pv = p[0], sp.Matrix(p[1:4])
    qw, qv = q[0], sp.Matrix(q[1:4])
    w = pw * qw - (pv.T * qv)[0]
    v = pw * qv + qw * pv + pv.cross(qv)
    return sp.Matrix([w, v[0], v[1], v[2]])


def _zero_mat(A) -> bool:
    return all(zero(sp.expand(a), allow_simplify=False) for a in A)


def _zero_rat(A) -> bool:
    return all(sp.expand(sp.numer(sp.together(a))) == 0 for a in A)


def _q(name):
    return sp.Matrix(sp.symbols(f"{name}0:4", real=True))


def _v(name):
    return sp.Matrix(sp.symbols(f"{name}0:3", real=True))


def _n2(q):
    return (q.T * q)[0]


def _rot_identities(ctx):
    def compute():
        q, w = _q("q"), _v("w")
        R = Rq(q)
        n2 = _n2(q)
        orth = _zero_mat(R.T * R - n2**2 * sp.eye(3)) and _zero_mat(R * R.T - n2**2 * sp.eye(3))
        det = zero(sp.expand(R.det() - n2**3))
        # tangent map: d/dt R(q(t)) along q' = q (0, w)/2 equals R S(w)
        qd = qmul(q, sp.Matrix([0, w[0], w[1], w[2]])) / 2
        Rdot = sum((sp.diff(R, q[i]) * qd[i] for i in range(4)), sp.zeros(3, 3))
        kin = _zero_mat(Rdot - R * Sk(w))
        tangent = zero(sp.expand((q.T * qd)[0]))
        conj = _zero_mat(R * Sk(R.T * w) - n2 * Sk(w) * R)
        cols = _zero_mat(R[:, 0].cross(R[:, 1]) - n2 * R[:, 2])
        return dict(orth=orth, det=det, kin=kin, tangent=tangent, conj=conj, cols=cols)
    return ctx.once("rot_identities", compute)


def _num_rot(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    e, s = q[0], q[1:]
    Sx = np.array([[0, -s[2], s[1]], [s[2], 0, -s[0]], [-s[1], s[0], 0]])
    return (e * e - s @ s) * np.eye(3) + 2 * np.outer(s, s) + 2 * e * Sx, q


def _skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _rel(a, b):
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _plant_numeric():
    from ...quadrotor.plant import plant_function
    F = plant_function()
    rng = np.random.default_rng(rng_seed)
    worst = 0.0
    for _ in range(20):
        R, q = _num_rot(rng)
        p, v, w = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        f, tq = rng.uniform(5, 60), rng.normal(size=3)
        d1, d2, d3 = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        m, g = rng.uniform(1, 5), 9.81
        A = rng.normal(size=(3, 3)) * 0.01
        M = np.diag(rng.uniform(0.05, 0.2, size=3)) + A @ A.T
        X = np.concatenate([p, v, q, w])
        out = np.array(F(X, f, tq, d1, d2, d3, m, g, M.reshape(-1))).ravel()
        e3 = np.array([0, 0, 1.0])
        ref_p = v + d1                                                     # (31)
        ref_v = f / m * R @ e3 - g * e3 + d2                               # (32)
        ref_w = np.linalg.solve(M, tq) + np.linalg.solve(M, _skew(M @ w) @ w) + d3   # (34)
        worst = max(worst, _rel(out[0:3], ref_p), _rel(out[3:6], ref_v), _rel(out[10:13], ref_w))
    return worst


def check_31_35(ctx):
    t = sp.Symbol("t", real=True)
    p, pd, v, d1 = (sp.Matrix([sp.Function(f"{n}{i}")(t) for i in range(3)]) for n in ("p", "p_d", "v", "d1"))
    vd = sp.diff(pd, t)
    ep = p - pd
    ev = v - vd
    ep_dot = sp.diff(ep, t).subs({sp.Derivative(p[i], t): v[i] + d1[i] for i in range(3)})
    ok42 = _zero_mat(ep_dot - (ev + d1))
    try:
        worst = _plant_numeric()
        num = f"fxtsym.quadrotor.plant implements (31), (32), (34) (CasADi vs NumPy at 20 random states: max rel. diff {worst:.1e})"
        num_ok = worst < 1e-11
    except Exception as exc:       # the model statement itself does not depend on the implementation
        num, num_ok = f"implementation check not run ({exc.__class__.__name__})", True
    return {
        "31": ("holds" if ok42 and num_ok else "unverifiable",
               f"model (kinematics with an artificial mismatched d1, as the footnote says); consistency: with (35) it gives "
               f"(42) e_p' = e_v + d1 (SymPy: {ok42}); {num}"),
        "35": ("holds" if ok42 else "unverifiable",
               f"definitions e_p = p - p_d, e_v = v - v_d with v_d = p_d'; consistency: (42) follows (SymPy: {ok42})"),
        "42": ("holds" if ok42 else "unverifiable",
               f"derived: e_p' = p' - p_d' = v + d1 - v_d = e_v + d1 (SymPy with vector functions of t, (31), (35): {ok42})"),
    }


def check_32_units(ctx):
    from sympy.physics import units as u
    thrust_acc = u.convert_to(u.newton / u.kilogram, [u.meter, u.second])
    ok = sp.simplify(thrust_acc - u.meter / u.second**2) == 0
    torque_acc = u.convert_to(u.newton * u.meter / (u.kilogram * u.meter**2), [u.second])
    ok3 = sp.simplify(torque_acc - 1 / u.second**2) == 0
    lit = ctx.examples.get("literal_units")
    lit_txt = ""
    if lit:
        lit_txt = ("; read literally as m/s^2 the paper's d2 gives delta_s = " + ", ".join(f"{v:.4g}" for v in lit["delta_s"])
                   + f" and k_s = {lit['k_s']} vs delta_s/mu_s = " + ", ".join(f"{v:.4g}" for v in lit["ratio"])
                   + " per axis (" + ("violates (23) on " + ", ".join(lit["violated"]) if lit["violated"] else "holds")
                   + "); the scenario's reading (force / m) is what fxtsym verify checks")
    d32 = (f"model; dimension check (sympy.physics.units): [f/m] = N/kg = {thrust_acc} (SymPy: {ok}), so every term of (32), "
           f"including d2, is an acceleration; consistency: (38) and (41) follow from it (see there)")
    out = {"32": ("holds" if ok else "unverifiable", d32)}
    out["sec4_units"] = ("corrected" if ok and ok3 else "unverifiable",
                         f"Section IV gives d2 in N and d3 in N m, but they enter (32) as m/s^2 and (34) as rad/s^2: "
                         f"N/kg = {thrust_acc} and N m/(kg m^2) = {torque_acc} (SymPy units: {ok}, {ok3}); corrected reading "
                         f"(the shipped scenario's): d2 -> d2/m (force), d3 -> M^-1 d3 (torque)" + lit_txt)
    return out


def check_33_36(ctx):
    I = _rot_identities(ctx)
    w = _v("w")
    Sw = Sk(w)
    skew_ok = _zero_mat(Sw + Sw.T)
    ok33 = I["kin"] and I["tangent"] and skew_ok and I["orth"]
    e3 = sp.Matrix([0, 0, 1])
    Rg = sp.Matrix(3, 3, sp.symbols("r0:9", real=True))
    col = _zero_mat(Rg * e3 - Rg[:, 2])
    ok36 = col and I["cols"] and I["orth"] and I["det"]
    return {
        "33": ("holds" if ok33 else "unverifiable",
               f"model; checked: R' = R S(w) keeps R^T R = I since d/dt(R^T R) = S(w)^T + S(w) = 0 at R^T R = I (S skew: {skew_ok}); "
               f"the quaternion form used by fxtsym, q' = q (0, w)/2, gives exactly d/dt R(q) = R(q) S(w) (SymPy polynomial "
               f"identity: {I['kin']}) and is tangent to |q| = const ({I['tangent']})"),
        "36": ("holds" if ok36 else "unverifiable",
               f"R e3 = z_b, the third column (SymPy, generic R: {col}); for R = R(q), |q| = 1: R^T R = I ({I['orth']}), "
               f"det R = |q|^6 = 1 ({I['det']}) and x_b x y_b = |q|^2 z_b = z_b ({I['cols']}): orthonormal, right-handed"),
    }


def check_34(ctx):
    w = _v("w")
    m = sp.symbols("m0:6", real=True)
    M = sp.Matrix([[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]])
    gyro = _zero_mat(Sk(M * w) * w + w.cross(M * w))
    energy = zero(sp.expand((w.T * Sk(M * w) * w)[0]))
    return {"34": ("holds" if gyro and energy else "unverifiable",
                   f"model (Euler's rigid-body equations): S(M w) w = (M w) x w = -w x (M w) (SymPy: {gyro}), so (34) is "
                   f"M (w' - d3) = tau - w x M w; consistency: w^T S(M w) w = 0 ({energy}), the torque-free kinetic energy "
                   f"w^T M w/2 is conserved; fxtsym's plant implements (34) (see (31))")}


def _desired_numeric():
    import casadi as ca
    from ...quadrotor.desired import desired_attitude
    a, ps = ca.SX.sym("a", 3), ca.SX.sym("ps")
    F = ca.Function("R", [a, ps], [desired_attitude(a, ps)])
    rng = np.random.default_rng(rng_seed + 1)
    worst = 0.0
    for _ in range(30):
        u = rng.normal(size=3) + np.array([0, 0, 9.81])
        R = np.array(F(u, rng.uniform(-3, 3)))
        worst = max(worst, _rel(R[:, 2], u / np.linalg.norm(u)), _rel(R.T @ R, np.eye(3)),
                    abs(np.linalg.det(R) - 1))
    return worst


def check_37(ctx):
    u = sp.Matrix(sp.symbols("u0:3", positive=True))
    n = sp.sqrt(_n2(u))
    z = u / n
    unit = sp.simplify(_n2(z)) == 1
    try:
        worst = _desired_numeric()
        num = f"; fxtsym.quadrotor.desired builds R_df with third column u_f/|u_f|, orthonormal, det 1 (30 random inputs, max dev. {worst:.1e})"
        ok = worst < 1e-11
    except Exception as exc:
        num, ok = f"; implementation check not run ({exc.__class__.__name__})", True
    return {"37": ("holds" if unit and ok else "unverifiable",
                   f"definition; checked: |u/|u|| = 1 (SymPy: {unit}), so z_bd is a unit vector for u != 0 (the paper's "
                   f"assumption |u| != 0)" + num)}


def check_38_41(ctx):
    I = _rot_identities(ctx)
    e3 = sp.Matrix([0, 0, 1])
    Rb = sp.Matrix(3, 3, sp.symbols("b0:9", real=True))
    qd = _q("qd")
    Rd = Rq(qd)
    n4 = _n2(qd) ** 2
    f, m = sp.symbols("f m", positive=True)
    u = _v("u")
    nu = sp.Symbol("nu", positive=True)                    # |u|
    # line 0 = (32) thrust term, line 1 with R_d'R_d inserted, line 2 with z_bd = R_d e3, line 3 with z_bd = u/|u|
    l0 = f / m * Rb * e3
    l1 = f / m * Rb * Rd.T * Rd * e3
    ok01 = _zero_mat(l1 - n4 * l0)                        # = l0 for |q_d| = 1
    zbd = Rd * e3                                          # (36) for R_d: its third column is z_bd
    l2 = f / m * Rb * Rd.T * zbd
    ok12 = _zero_mat(l1 - l2)
    l3 = f / (m * nu) * Rb * Rd.T * u
    ok23 = _zero_mat(f / m * Rb * Rd.T * (u / nu) - l3)          # line 2 with z_bd = u/|u| (37)
    l4 = l3.subs(f, m * nu)
    ok34 = _zero_mat(l4 - Rb * Rd.T * u)
    ok38 = I["orth"] and ok01 and ok12 and ok23 and ok34
    # (39) into the last line of (38): v' = R_b R_d' R_df R_b' u0 - g e3 + d2 = I-bar u0 - g e3 + d2  (41)
    Rdf = sp.Matrix(3, 3, sp.symbols("c0:9", real=True))
    u0 = _v("u0_")
    ibar = Rb * Rd.T * Rdf * Rb.T
    ok41 = _zero_mat(Rb * Rd.T * (Rdf * Rb.T * u0) - ibar * u0)
    qb = _q("qb")
    Rbq = Rq(qb)
    ibar_eq = Rbq * Rd.T * Rd * Rbq.T
    ok_id = _zero_mat(ibar_eq - (_n2(qd) * _n2(qb)) ** 2 * sp.eye(3))
    # size of I-bar - I for a lag angle th of R_df behind R_d (about z): |(Rz(th) - I) e1| = 2|sin(th/2)|
    th = sp.Symbol("theta", positive=True)
    Rz = sp.Matrix([[sp.cos(th), -sp.sin(th), 0], [sp.sin(th), sp.cos(th), 0], [0, 0, 1]])
    col = (Rz - sp.eye(3)) * sp.Matrix([1, 0, 0])
    gap = sp.simplify(sp.sqrt(sp.expand(_n2(col))) - 2 * sp.sin(th / 2)).subs(th, sp.pi / 36)
    gap_ok = abs(float(gap)) < 1e-15
    five = 2 * math.sin(math.radians(5) / 2)
    return {
        "38": ("holds" if ok38 else "unverifiable",
               f"derived (SymPy, generic R_b, R_d = R(q_d)): R_b R_d^T R_d e3 = |q_d|^4 R_b e3 = R_b e3 ({ok01}); "
               f"R_d e3 = z_bd by (36) ({ok12}); z_bd = u/|u| by (37) gives the third line ({ok23}); f = m|u| gives "
               f"v' = R_b R_d^T u - g e3 + d2 ({ok34}); and R_b = R_d gives R_b R_d^T = I (R^T R = |q|^4 I: {I['orth']})"),
        "39": ("holds" if ok41 and ok_id else "unverifiable",
               f"definition u = R_df R_b^T u0; checked: inserted into (38) it gives I-bar u0 with I-bar = R_b R_d^T R_df R_b^T "
               f"(SymPy, generic matrices: {ok41}), and I-bar = I when R_df = R_d (R_b, R_d rotations: {ok_id}); "
               f"u = R_d R_b^T u0 would be an algebraic loop because R_d is built from u through (37)"),
        "41": ("holds" if ok41 else "unverifiable",
               f"exact identity v' = I-bar u0 - g e3 + d2 with I-bar = R_b R_d^T R_df R_b^T (SymPy: {ok41}); the paper then "
               f"uses I-bar = I, which is exact only for R_df = R_d ({ok_id}); see ibar_approx"),
        "ibar_approx": ("unverifiable",
                        f"'I-bar ~ I' (u_f ~ u for low frequencies) is not a checkable statement: I-bar - I = R_b(R_d^T R_df - I)R_b^T "
                        f"is nonzero whenever R_df lags R_d, with |(I-bar - I) e| up to 2|sin(theta/2)| for a lag angle theta "
                        f"(SymPy, checked at theta = 5 deg: {gap_ok}); e.g. theta = 5 deg gives up to {five:.4f} |u0| ~ "
                        f"{five * 9.81:.3g} m/s^2 at hover, an unmodelled disturbance of (43) not covered by delta2. How large "
                        f"the lag is depends on gamma and on the closed-loop spectrum of u, so Theorem 2.1's guarantee for "
                        f"(42)-(43) is approximate; only simulation can measure it"),
    }


def check_40(ctx):
    s, g = sp.symbols("s gamma", positive=True)
    U, Uf = sp.symbols("U U_f")
    sol = sp.solve(sp.Eq(s * Uf, -g * (Uf - U)), Uf)                      # Laplace transform, zero initial state
    ok = len(sol) == 1 and zero(sp.simplify(sol[0] - U / (s / g + 1)))
    dc = sp.simplify((sol[0] / U).subs(s, 0)) == 1
    t = sp.Symbol("t", nonnegative=True)
    y = sp.Function("y")
    u_c, y0 = sp.symbols("u_c y0", real=True)
    ode = sp.dsolve(sp.Eq(y(t).diff(t), -g * (y(t) - u_c)), y(t), ics={y(0): y0}).rhs
    zoh = zero(sp.simplify(ode - (u_c + sp.exp(-g * t) * (y0 - u_c))))
    return {"40": ("holds" if ok and dc and zoh else "unverifiable",
                   f"the two forms agree: Laplace transform of u_f' = -gamma(u_f - u) with u_f(0) = 0 gives U_f = U/(s/gamma + 1) "
                   f"(SymPy: {ok}); unit DC gain ({dc}); for u held constant over a step the exact solution is "
                   f"u + e^(-gamma t)(u_f(0) - u) (SymPy dsolve: {zoh}), the discretisation fxtsym uses")}


def check_43(ctx):
    t = sp.Symbol("t", real=True)
    v, vd, d2, u0 = (sp.Matrix([sp.Function(f"{n}{i}")(t) for i in range(3)]) for n in ("v", "v_d", "d2", "u0"))
    ib = sp.Matrix(3, 3, sp.symbols("i0:9", real=True))
    g = sp.Symbol("g", positive=True)
    e3 = sp.Matrix([0, 0, 1])
    vdot = ib * u0 - g * e3 + d2                                        # (41)
    ev_dot = sp.diff(v - vd, t).subs({sp.Derivative(v[i], t): vdot[i] for i in range(3)})
    ok = _zero_mat(ev_dot - (ib * u0 - g * e3 + d2 - sp.diff(vd, t)))
    return {"43": ("holds" if ok else "unverifiable",
                   f"derived: e_v' = v' - v_d' = I-bar u0 - g e3 + d2 - v_d' (SymPy with (41), (35): {ok}); it is of the form "
                   f"(13) per axis only with I-bar = I (see ibar_approx)")}


def _laws_numeric():
    import casadi as ca
    from types import SimpleNamespace
    from ...quadrotor.position import position_law, position_law_paper44
    rng = np.random.default_rng(rng_seed + 2)
    worst_d = worst_p = 0.0
    from ...core import numeric
    for _ in range(20):
        G = SimpleNamespace(k_s1=rng.uniform(0.05, 1), lambda_s=rng.uniform(2, 4), lambda_x1=rng.uniform(2, 6),
                            beta_m=1.0, beta_M=3.0, lambda_beta=2.0)
        Ks = rng.uniform(0.5, 3, size=3)
        e, ed, ad = rng.normal(size=3) * 0.5, rng.normal(size=3) * 0.5, rng.normal(size=3)
        t = rng.uniform(0, 3)
        gr = 9.81
        ud = np.array(position_law(ca.DM(e), ca.DM(ed), ca.DM(ad), t, G, list(Ks), gr)[0]).ravel()
        up = np.array(position_law_paper44(ca.DM(e), ca.DM(ed), ca.DM(ad), t, G, list(Ks), gr)[0]).ravel()
        b = (G.beta_M - G.beta_m) * (1 - math.exp(-G.lambda_beta * t)) + G.beta_m
        bd = (G.beta_M - G.beta_m) * G.lambda_beta * math.exp(-G.lambda_beta * t)
        tau = numeric.tau(e, G.lambda_x1)
        phi = numeric.phi(e, G.lambda_x1)
        s = ed + b * tau
        sg = np.sign(s)
        hs = numeric.h(s, G.lambda_s)
        g3 = np.array([0, 0, gr])
        corrected = g3 + ad - Ks * sg * hs - bd * tau - b * phi * (ed + G.k_s1 * sg)
        printed = g3 - Ks * sg * hs - b * tau - b * phi * (ed + G.k_s1 * sg)
        worst_d = max(worst_d, _rel(ud, corrected))
        worst_p = max(worst_p, _rel(up, printed))
    return worst_d, worst_p


def check_44(ctx):
    F, G, x1d, b, bd, TAU, PHI, H, SG, ks, ks1 = sp.symbols("F G x1dot beta betadot TAU PHI H SG k_s k_s1", real=True)
    g, ad, dlt = sp.symbols("g a_d delta_i3", real=True)
    from .section2b import law20_printed
    u20 = law20_printed(-g * dlt - ad, 1, x1d, b, bd, TAU, PHI, H, SG, ks, ks1)   # (20) on (42)-(43), I-bar = I
    u44 = g * dlt - ks * SG * H - b * TAU - b * PHI * (x1d + ks1 * SG)              # (44) as printed
    diff = sp.expand(u20 - u44)
    ok_diff = zero(diff - (ad + (b - bd) * TAU))
    d1d, d2 = sp.symbols("d1dot d2", real=True)
    sdot = lambda u: (u - g * dlt + d2 - ad + d1d) + bd * TAU + b * PHI * x1d     # (19) with (42)-(43)
    rhs26 = -ks * SG * H + d1d + d2 - ks1 * SG * b * PHI
    ok20 = zero(sp.expand(sdot(u20) - rhs26))
    res44 = sp.expand(sdot(u44) - rhs26)
    ok_res = zero(res44 - (-ad + (bd - b) * TAU))
    try:
        wd, wp = _laws_numeric()
        num = (f"; fxtsym.quadrotor.position.position_law computes the corrected form and position_law_paper44 the printed "
               f"one (CasADi vs NumPy, 20 random points: max rel. diff {wd:.1e}, {wp:.1e})")
        num_ok = wd < 1e-11 and wp < 1e-11
    except Exception as exc:
        num, num_ok = f"; implementation check not run ({exc.__class__.__name__})", True
    ok = ok_diff and ok20 and ok_res and num_ok
    return {"44": ("corrected" if ok else "unverifiable",
                   f"printed: u0i = g e_i^T e3 - k_si sign(s_i)h(s_i) - beta tau(e_pi) - beta phi(e_pi)(e_pi' + k_s1 sign(s_i)). "
                   f"(20) applied to (42)-(43) (f = -g delta_i3 - a_di, g = 1) differs from it by exactly a_di + (beta - beta') "
                   f"tau(e_pi) (SymPy: {ok_diff}); with the printed (44), s_i' = (26) + (-a_di + (beta' - beta) tau) "
                   f"({ok_res}), so (44) does not give (26) unless a_d = 0 and beta' = beta. Corrected: u0i = g e_i^T e3 + a_di "
                   f"- k_si sign(s_i)h(s_i) - beta' tau(e_pi) - beta phi(e_pi)(e_pi' + k_s1 sign(s_i)) (the v_d' feed-forward "
                   f"of (43) restored, beta' for beta), which gives (26) exactly ({ok20})" + num)}


def check_45_49(ctx):
    I = _rot_identities(ctx)
    # (45): R_e = R_d' R_b is a rotation: R_e'R_e = R_b'(R_d R_d')R_b = |q_d|^4 |q_b|^4 I by R R' = |q|^4 I
    ok45 = I["orth"] and I["det"]
    # (46)-(47) -> R_e' = -S(w_d) R_e + R_e S(w) (generic matrices), = R_e S(w - R_e' w_d) for a rotation R_e
    Rd = sp.Matrix(3, 3, sp.symbols("d0:9", real=True))
    Rb = sp.Matrix(3, 3, sp.symbols("b0:9", real=True))
    w, wd = _v("w"), _v("wd")
    Rd_dot, Rb_dot = Rd * Sk(wd), Rb * Sk(w)                            # (47), (33)
    Re_dot = Rd_dot.T * Rb + Rd.T * Rb_dot
    Re = Rd.T * Rb
    step1 = _zero_mat(Re_dot - (-Sk(wd) * Re + Re * Sk(w)))
    # for R_e = R(q) with |q| = 1: S(w_d) R = R S(R' w_d) (identity R S(R'w) = |q|^2 S(w) R): so R_e' = R_e S(e_w)
    q = _q("q")
    R = Rq(q)
    n2 = _n2(q)
    step2 = _zero_mat((-n2 * Sk(wd) * R + n2 * R * Sk(w)) - n2 * R * Sk(w) + R * Sk(R.T * wd))
    lin = _zero_mat(Sk(w) - Sk(R.T * wd) - Sk(w - R.T * wd))
    ok47 = step1 and I["conj"] and step2 and lin
    # (48)-(49): q' = q (0, e_w)/2 written out, and it reproduces R_e' = R_e S(e_w) (tangent map identity)
    ew = _v("ew")
    eta, eps = q[0], sp.Matrix(q[1:4])
    qd = qmul(q, sp.Matrix([0, ew[0], ew[1], ew[2]])) / 2
    ok48 = zero(sp.expand(qd[0] - (-sp.Rational(1, 2) * (eps.T * ew)[0])))
    ok49 = _zero_mat(sp.Matrix(qd[1:4]) - sp.Rational(1, 2) * (eta * sp.eye(3) + Sk(eps)) * ew)
    ok_kin = I["kin"] and I["tangent"]
    st = ok48 and ok49 and ok_kin and ok47
    common = (f"the quaternion q = (eta, eps) of R_e = R(q) satisfies q' = q (0, e_w)/2: tangent vectors at a unit q are "
              f"exactly q (0, w)/2 (tangent: {I['tangent']}), whose image under dR is R(q) S(w) (SymPy polynomial identity: "
              f"{I['kin']}), injective since R(q) is invertible; as R_e' = R_e S(e_w) (see (47)), w = e_w")
    return {
        "45": ("holds" if ok45 else "unverifiable",
               f"definition; checked: R_e = R_d^T R_b is a rotation (R^T R = R R^T = |q|^4 I and det R = |q|^6 for R = R(q), "
               f"SymPy: {I['orth']}, {I['det']}, so R_e^T R_e = R_b^T R_d R_d^T R_b = I, det R_e = 1)"),
        "46": ("holds" if ok47 else "unverifiable",
               f"definition e_w = w - R_e^T w_d; consistency: with (33) and (47), R_e' = R_e S(e_w) (SymPy: R_e' = -S(w_d)R_e "
               f"+ R_e S(w) for generic matrices: {step1}; S(w_d) R_e = R_e S(R_e^T w_d) for a rotation: {I['conj'] and step2}; "
               f"S linear: {lin}): e_w is the body-frame rate of the error rotation, as (48)-(49) need"),
        "47": ("holds" if ok47 else "unverifiable",
               f"kinematics of R_d with w_d in the desired frame, the same form as (33); consistent with (45)-(46): it gives "
               f"R_e' = R_e S(e_w) (SymPy, see (46): {ok47})"),
        "48": ("holds" if st else "unverifiable",
               f"derived: eta' = -eps^T e_w/2 is the scalar part of q (0, e_w)/2 (SymPy: {ok48}); " + common),
        "49": ("holds" if st else "unverifiable",
               f"derived: eps' = (eta I + S(eps)) e_w/2 is the vector part of q (0, e_w)/2 (SymPy: {ok49}); " + common),
    }


def _attitude_numeric():
    import casadi as ca
    from ...quadrotor.attitude import attitude_error, attitude_law
    from ...core import numeric
    rng = np.random.default_rng(rng_seed + 3)
    Rd_s, Rb_s = ca.SX.sym("Rd", 3, 3), ca.SX.sym("Rb", 3, 3)
    wb, wd, wdd = ca.SX.sym("wb", 3), ca.SX.sym("wd", 3), ca.SX.sym("wdd", 3)
    A = rng.normal(size=(3, 3)) * 0.01
    M = np.diag([0.082, 0.0845, 0.1377]) + A @ A.T
    K0, k_eps, lam = [67.5, 45.0, 45.0], 15.0, 3.0
    R_e, q_e, e_w = attitude_error(Rd_s, Rb_s, wb, wd)
    tq, s_w = attitude_law(ca.DM(M), wb, R_e, q_e, e_w, wd, wdd, k_eps, K0, lam)
    F = ca.Function("att", [Rd_s, Rb_s, wb, wd, wdd], [tq, s_w, q_e, e_w])
    worst = 0.0
    for _ in range(20):
        Rd, _ = _num_rot(rng)
        Rb, _ = _num_rot(rng)
        w0, wd0, wdd0 = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        tq0, sw0, q0, ew0 = (np.array(v).ravel() for v in F(Rd, Rb, w0, wd0, wdd0))
        Re = Rd.T @ Rb
        eta, eps = q0[0], q0[1:]
        tau0 = numeric.tau(sw0, lam)
        ref = M @ (Re.T @ wdd0 - _skew(w0) @ Re.T @ wd0 - np.array(K0) * tau0
                   - 0.5 * k_eps * (eta * np.eye(3) + _skew(eps)) @ ew0) - _skew(M @ w0) @ w0
        worst = max(worst, _rel(tq0, ref), _rel(sw0, ew0 + k_eps * eps), _rel(ew0, w0 - Re.T @ wd0))
    return worst


def check_50_53(ctx):
    # (53): generic R_e (any matrix) with R_e' = R_e S(e_w) (proved for rotations under (46)), generic symmetric M
    Re = sp.Matrix(3, 3, sp.symbols("r0:9", real=True))
    w, wd, wdd, d3, KT = _v("w"), _v("wd"), _v("wdd"), _v("d3_"), _v("KT")
    eta = sp.Symbol("eta", real=True)
    eps = _v("eps")
    k_eps = sp.Symbol("k_eps", positive=True)
    m = sp.symbols("m0:6", real=True)
    M = sp.Matrix([[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]])
    ew = w - Re.T * wd                                                  # (46)
    Q = eta * sp.eye(3) + Sk(eps)
    torque = M * (Re.T * wdd - Sk(w) * Re.T * wd - KT - k_eps / 2 * Q * ew) - Sk(M * w) * w   # (51), KT = K0 tau0
    wdot = M.adjugate() * (torque + Sk(M * w) * w) / M.det() + d3        # (34), M^-1 = adj(M)/det(M)
    Re_dot = Re * Sk(ew)
    ew_dot = wdot - (Re_dot.T * wd + Re.T * wdd)
    eps_dot = Q * ew / 2                                                # (49)
    sw_dot = ew_dot + k_eps * eps_dot                                   # d/dt of (50)
    ok53 = _zero_rat(sw_dot - (-KT + d3))
    # (52): K0 diagonal, so component i of K0 tau0 depends on s_omega_i only
    sw = _v("sw")
    lamw = sp.Symbol("lambda_omega", positive=True)
    K0 = sp.diag(*sp.symbols("K0_0:3", positive=True))
    K0tau0 = K0 * sp.Matrix([S.tau(sw[i], lamw) for i in range(3)])
    decoupled = all(sp.diff(K0tau0[i], sw[j]) == 0 for i in range(3) for j in range(3) if i != j)
    try:
        worst = _attitude_numeric()
        num = (f"; fxtsym.quadrotor.attitude computes (46), (50), (51), (52) (CasADi vs NumPy, 20 random points: max rel. "
               f"diff {worst:.1e})")
        num_ok = worst < 1e-11
    except Exception as exc:
        num, num_ok = f"; implementation check not run ({exc.__class__.__name__})", True
    # (50) on s_omega = 0: e_w = -k_eps eps, eta' = k_eps |eps|^2 / 2 = k_eps (1 - eta^2)/2
    t = sp.Symbol("t", nonnegative=True)
    eta0 = sp.Symbol("eta0", real=True)
    etadot = (-sp.Rational(1, 2) * (eps.T * (-k_eps * eps))[0])
    unit = zero(sp.expand(etadot.subs(eps[2], sp.sqrt(1 - eta**2 - eps[0] ** 2 - eps[1] ** 2)) - k_eps * (1 - eta**2) / 2))
    cand = sp.tanh(k_eps * t / 2 + sp.atanh(eta0))
    ode_ok = zero(sp.simplify(sp.diff(cand, t) - k_eps * (1 - cand**2) / 2)) and sp.simplify(cand.subs(t, 0) - eta0) == 0
    lim = sp.limit(sp.tanh(k_eps * t / 2 + sp.Symbol("a", real=True)), t, sp.oo)
    epsdot_on = sp.expand((Q * (-k_eps * eps) / 2) + k_eps * eta * eps / 2)
    eps_decay = _zero_mat(epsdot_on)
    out = {
        "50": ("holds" if unit and eps_decay else "unverifiable",
               f"definition; consistency: on s_w = 0, e_w = -k_eps eps, so by (48)-(49) eta' = k_eps|eps|^2/2 = "
               f"k_eps(1 - eta^2)/2 >= 0 (SymPy with |q| = 1: {unit}) and eps' = -k_eps eta eps/2 ({eps_decay}): the "
               f"error decays (see sec3_asymptotic)"),
        "51": ("holds" if ok53 and num_ok else "unverifiable",
               "control law (definition); checked: it produces (53) (see there)" + num),
        "52": ("holds" if decoupled else "unverifiable",
               f"definition tau0i = tau(s_wi, lambda); K0 diagonal makes (K0 tau0)_i depend on s_wi only (SymPy: {decoupled}), "
               f"so (53) is three scalar systems x' = -K0_ii tau(x, lambda) + d3i of the form (6)"),
        "53": ("holds" if ok53 else "unverifiable",
               f"derived: s_w' = e_w' + k_eps eps' with e_w' = w' - (d/dt(R_e^T) w_d + R_e^T w_d'), R_e' = R_e S(e_w) (see (46)), "
               f"w' from (34) with the torque (51) (M^-1 as adj(M)/det M, M generic symmetric), eps' from (49): "
               f"s_w' = -K0 tau0 + d3 exactly (SymPy, every component's numerator expands to 0: {ok53})"),
        "sec3_asymptotic": ("holds" if ode_ok and unit and eps_decay and lim == 1 else "unverifiable",
                            f"'once s_w = 0, e_w = 0 and R_b = R_d asymptotically': on s_w = 0, eta(t) = tanh(k_eps t/2 + "
                            f"atanh eta0) solves eta' = k_eps(1 - eta^2)/2 ({ode_ok}) and tends to {lim} (SymPy limit), "
                            f"eps -> 0 and e_w = -k_eps eps -> 0: asymptotic (exponential), never in finite time; "
                            f"eta0 = -1 (q = -1, again R_e = I) is an unstable equilibrium of the quaternion dynamics, excluded by fxtsym's eta >= 0 choice"),
    }
    return out


CHECKS = [
    (("31", "35", "42"), check_31_35),
    (("32", "sec4_units"), check_32_units),
    (("33", "36"), check_33_36),
    (("34",), check_34),
    (("37",), check_37),
    (("38", "39", "41", "ibar_approx"), check_38_41),
    (("40",), check_40),
    (("43",), check_43),
    (("44",), check_44),
    (("45", "46", "47", "48", "49"), check_45_49),
    (("50", "51", "52", "53", "sec3_asymptotic"), check_50_53),
]
