"""The position law is (20) applied to (42)-(43); where (44) as printed differs, the tests say so."""

import casadi as ca
import numpy as np
import sympy as sp

from fxtsym.core import scalar as S
from fxtsym.quadrotor.position import position_law, position_law_paper44

from symcheck import is_zero  # noqa: E402


class _Gains:
    def __init__(self, **kw):
        self.__dict__.update(kw)


def _symbolic_setup():
    e_p = [sp.Symbol(f"e_p{i}", positive=True) for i in range(3)]   # the x1 > 0 branch of sign/abs
    e_pd = sp.symbols("edot0:3", real=True)
    a_d = sp.symbols("a_d0:3", real=True)
    t = sp.Symbol("t", positive=True)
    K_s = sp.symbols("K_s0:3", positive=True)
    g = sp.Symbol("g", positive=True)
    gains = _Gains(k_s1=sp.Symbol("k_s1", positive=True), lambda_s=sp.Integer(3), lambda_x1=sp.Integer(3),
                   beta_m=sp.Integer(1), beta_M=sp.Integer(3), lambda_beta=sp.Integer(2))
    return e_p, e_pd, a_d, t, K_s, g, gains


def _sdot_minus_26(law):
    """s_i' along (42)-(43) with u0 = law, minus the right side of (26), per axis (I-bar = I)."""
    e_p, e_pd, a_d, t, K_s, g, G = _symbolic_setup()
    u0, s = law(sp.Matrix(e_p), sp.Matrix(e_pd), sp.Matrix(a_d), t, G, K_s, g, S.SYMPY)
    d1d, d2 = sp.symbols("d1dot0:3", real=True), sp.symbols("d2_0:3", real=True)
    b = S.beta(t, G.beta_m, G.beta_M, G.lambda_beta)
    out = []
    for i in range(3):
        tau = S.tau(e_p[i], G.lambda_x1)
        # (43): e_v' = u0 - g e3 + d2 - a_d; (42) differentiated: e_p'' = e_v' + d1'
        e_pdd = u0[i] - (g if i == 2 else 0) + d2[i] - a_d[i] + d1d[i]
        s_dot = e_pdd + sp.diff(b, t) * tau + b * sp.diff(tau, e_p[i]) * e_pd[i]
        ss = sp.Symbol("s", real=True)
        rhs26 = (-K_s[i] * sp.sign(ss) * S.h(ss, G.lambda_s) + d1d[i] + d2[i]
                 - G.k_s1 * sp.sign(ss) * b * S.phi(e_p[i], G.lambda_x1)).subs(ss, s[i])
        out.append(s_dot - rhs26)
    return out, (e_p, a_d, t, G, b)


def test_position_law_is_20_applied_to_42_43():
    diffs, _ = _sdot_minus_26(position_law)
    for d in diffs:
        ok, worst = is_zero(d)
        assert ok, worst


def test_printed_44_differs_from_20_in_two_named_places():
    """(44) as printed does not give (26).  The residual is exactly two terms:

    1. missing feed-forward of the desired acceleration: (44) lacks +a_d,i (the -v_d' of (43));
    2. beta instead of beta': (44) has -beta tau(e_pi) where (20) gives -beta' tau(e_pi).
    """
    diffs, (e_p, a_d, t, G, b) = _sdot_minus_26(position_law_paper44)
    bdot = sp.diff(b, t)
    for i in range(3):
        tau = S.tau(e_p[i], G.lambda_x1)
        expected = -a_d[i] + (bdot - b) * tau   # (44) minus (20)
        assert is_zero(diffs[i] - expected)[0]
        assert not is_zero(diffs[i])[0]


def test_44_lacks_desired_acceleration_feedforward():
    e = ca.DM([0.1, -0.2, 0.3]); ed = ca.DM([0.05, 0.0, -0.1]); a_d = ca.DM([1.0, -2.0, 0.5])
    G = _Gains(k_s1=0.1, lambda_s=3.0, lambda_x1=3.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)
    K = [1.5, 1.5, 1.5]
    t = 40.0   # beta' ~ 0 and beta = beta_M: only the a_d difference remains ... plus beta tau
    u_d, _ = position_law(e, ed, a_d, t, G, K, 9.81)
    u_p, _ = position_law_paper44(e, ed, a_d, t, G, K, 9.81)
    tau = np.array([float(S.tau(ca.DM(x), 3.0, S.CASADI_DOUBLE)) for x in [0.1, -0.2, 0.3]])
    diff = np.array(u_d - u_p).ravel()
    np.testing.assert_allclose(diff, np.array([1.0, -2.0, 0.5]) + 3.0 * tau, rtol=1e-12)


def test_laws_agree_when_a_d_zero_and_beta_dot_equals_beta():
    # beta' = beta at one instant: (beta_M - beta_m) l e^{-lt} = (beta_M - beta_m)(1 - e^{-lt}) + beta_m
    G = _Gains(k_s1=0.1, lambda_s=3.0, lambda_x1=3.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)
    t = float(sp.nsolve(2 * 2 * sp.exp(-2 * sp.Symbol("t")) - (2 * (1 - sp.exp(-2 * sp.Symbol("t"))) + 1), 0.2))
    e = ca.DM([0.1, -0.2, 0.3]); ed = ca.DM([0.05, 0.0, -0.1]); z = ca.DM.zeros(3)
    u_d, s_d = position_law(e, ed, z, t, G, [1.5] * 3, 9.81)
    u_p, s_p = position_law_paper44(e, ed, z, t, G, [1.5] * 3, 9.81)
    np.testing.assert_allclose(np.array(u_d), np.array(u_p), rtol=1e-12)
    np.testing.assert_allclose(np.array(s_d), np.array(s_p), rtol=1e-15)
