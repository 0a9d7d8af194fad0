"""Fault injection for the paper audit: every entry must notice a wrong implementation.

Each case replaces one piece the checks rely on by a plausibly wrong version -- a fxtsym implementation
(tau, phi, h, beta', the sliding variable, (20), the plant, R_df, the attitude law, the certificate
checker), or the audit's own transcription of a printed formula (the reconstructed (5), (11) as
printed, (20) as printed, the bound (4), R(q), the quaternion product, S(w), the units), or the exact
zero test the derivations end in -- and runs the checks of the listed entries.  Every listed entry must
then report something other than its correct status (``EXPECTED`` in test_audit.py): a check whose
verdict does not depend on what it checks would pass an injected bug unnoticed.  A check that raises
is reported ``unverifiable`` by run_audit, which also counts as noticing.

Every entry is covered by at least one case (test_every_entry_is_covered) except ``ibar_approx``, whose
status is ``unverifiable`` by its nature (the statement "I-bar ~ I" is not checkable; it computes only
an illustration for its detail).
"""
from __future__ import annotations

import types

import casadi as ca
import pytest
import sympy as sp

from fxtsym.core import general as GEN, scalar as S
from fxtsym.quadrotor import attitude as ATT, desired as DES, plant as PL, position as POS
from fxtsym.verification import certificate as CERT
from fxtsym.verification.audit import AuditContext, CLAIM_IDS, EQUATION_IDS, run_audit
from fxtsym.verification.audit import numeric as N, section2a as A2, section2b as B2, section3 as S3

from test_audit import EXPECTED

NOT_CHECKABLE = {"ibar_approx"}


@pytest.fixture(scope="module")
def shared_inputs():
    """The certificate and design range are inputs of the audit (computed once; not what is injected here)."""
    ctx = AuditContext()
    return ctx.certificate(), ctx.design_range()


def _fast_two_precisions(fn, dps=(30, 45), rtol=1e-20):
    """The audit's mpmath evidence at 30 digits only (speed; the injected faults change values by far more)."""
    with N.mp.workdps(dps[0]):
        out = fn()
    v = out[0] if isinstance(out, tuple) else out
    return float(v), 0.0, 0.0


# ------------------------------------------------------------------------------------------ wrong pieces

def _wrap(orig, post):
    return lambda *a, **k: post(orig(*a, **k))


def inj_sig(mp_):
    mp_.setattr(S, "sig", lambda x, lam, B=S.SYMPY: B.sign(x) * B.abs(x) ** (lam * B.tanh(x)))   # tanh(x), not tanh(x^2)


def inj_tau_doubled(mp_):
    mp_.setattr(S, "tau", _wrap(S.tau, lambda v: 2 * v))                 # slope 2/tanh(1) at 0


def inj_phi_shifted(mp_):
    mp_.setattr(S, "phi", _wrap(S.phi, lambda v: v + sp.Rational(1, 10)))


def inj_tau_over_x(mp_):
    orig = S.tau_over_x
    mp_.setattr(S, "tau_over_x", lambda x, lam, B=S.SYMPY: orig(x, lam, B) * (1 + x**2))


def inj_h(mp_):
    orig = S.h
    mp_.setattr(S, "h", lambda s, lam, B=S.SYMPY: orig(s, 2 * lam, B))


def inj_beta_dot(mp_):
    mp_.setattr(S, "beta_dot", lambda t, bm, bM, lb, B=S.SYMPY: (bM - bm) * B.exp(-lb * t))   # lambda_beta lost


def inj_tau_coupled(mp_):
    orig = S.tau
    mp_.setattr(S, "tau", lambda x, lam, B=S.SYMPY: orig(x, lam, B) + sp.Symbol("sw1", real=True) / 1000)


def inj_sliding_variable(mp_):
    mp_.setattr(GEN, "sliding_variable", lambda x1, x1d, t, g, B=S.CASADI_DOUBLE:
                x1d - S.beta(t, g.beta_m, g.beta_M, g.lambda_beta, B) * S.tau(x1, g.lambda_x1, B))


def inj_law20(mp_):
    orig = GEN.law20

    def bad(f, g, x1, x1d, t, gains, B=S.CASADI_DOUBLE, shaping=None):
        G = types.SimpleNamespace(**{**vars(gains), "k_s1": -gains.k_s1})
        return orig(f, g, x1, x1d, t, G, B, shaping)
    mp_.setattr(GEN, "law20", bad)


def inj_law20_printed(mp_):
    mp_.setattr(B2, "law20_printed", lambda F, G, x1dot, b, bd, TAU, PHI, H, SG, ks, ks1:
                -(F + ks * SG * H + b * PHI * (x1dot + ks1 * SG) + b * TAU) / G)          # beta for beta'


def inj_bound4(mp_, mod):
    orig = A2.bound4
    mp_.setattr(mod, "bound4", lambda *a: (lambda b, th, m: (b / 2, th, m))(*orig(*a)))


def inj_exponent5(mp_):
    mp_.setattr(A2, "exponent5", lambda z, l: sp.Rational(1, 2) * (1 - sp.tanh(z**2) / A2.T1) + l * sp.tanh(z**2))


def inj_11_not_proved(mp_):
    """The check of (11) fails (as it does for a wrong phi or a wrong transcription of (11)): (19) uses its result."""
    def bad(ctx):
        ctx.shared["tau_derivative_is_phi"] = False
        return {"5": ("unverifiable", "injected"), "11": ("unverifiable", "injected")}
    mp_.setattr(A2, "check_5_11", bad)


def inj_s_m_bracket(mp_):
    orig = A2._s_m_bracket
    mp_.setattr(A2, "_s_m_bracket", lambda steps=52: (0.5, 1.2, orig(steps)[2]))


def inj_tau_mp(mp_):
    orig = N.tau_mp
    mp_.setattr(N, "tau_mp", lambda x, lam: -orig(x, lam))


def inj_checker(mp_):
    mp_.setattr(CERT, "check_certificate", lambda cert, **k: False)


def inj_zero(mp_, *mods):
    for m in mods:
        mp_.setattr(m, "zero", lambda *a, **k: False)


def inj_zero3(mp_):
    inj_zero(mp_, S3)
    mp_.setattr(S3, "_zero_mat", lambda A: False)
    mp_.setattr(S3, "_zero_rat", lambda A: False)


def inj_plant_gravity(mp_):
    orig = PL.plant_function

    def bad():
        F = orig()
        ins = [ca.SX.sym(F.name_in(i), F.size1_in(i)) for i in range(F.n_in())]
        args = list(ins)
        args[7] = -args[7]
        return ca.Function("bad", ins, [F(*args)])
    mp_.setattr(PL, "plant_function", bad)


def inj_desired_attitude(mp_):
    orig = DES.desired_attitude
    mp_.setattr(DES, "desired_attitude", lambda u_f, psi_d, tiny=1e-9: orig(-u_f, psi_d, tiny))


def inj_attitude_law(mp_):
    orig = ATT.attitude_law

    def bad(M, wb, Re, qe, ew, wd, wdd, k_eps, K0, lam, B=S.CASADI_DOUBLE, surface=None):
        return orig(M, wb, Re, qe, ew, wd, 0 * wdd, k_eps, K0, lam, B, surface)        # omega_d' dropped
    mp_.setattr(ATT, "attitude_law", bad)


def inj_paper44(mp_):
    mp_.setattr(POS, "position_law", POS.position_law_paper44)


def inj_Rq(mp_):
    def bad(q):
        eta, e = q[0], sp.Matrix(q[1:4])
        return (eta**2 - (e.T * e)[0]) * sp.eye(3) - 2 * e * e.T + 2 * eta * S3.Sk(e)
    mp_.setattr(S3, "Rq", bad)


def inj_qmul(mp_):
    def bad(p, q):
        pw, pv = p[0], sp.Matrix(p[1:4])
        qw, qv = q[0], sp.Matrix(q[1:4])
        v = pw * qv + qw * pv - pv.cross(qv)
        return sp.Matrix([pw * qw - (pv.T * qv)[0], v[0], v[1], v[2]])
    mp_.setattr(S3, "qmul", bad)


def inj_Sk(mp_):
    orig = S3.Sk
    mp_.setattr(S3, "Sk", lambda w: orig(w).T)


def inj_units(mp_):
    from sympy.physics import units as u
    orig = u.convert_to
    mp_.setattr(u, "convert_to", lambda expr, target, *a, **k: 2 * orig(expr, target, *a, **k))


CASES = {
    "sig: tanh(x) for tanh(x^2)": (inj_sig, {"1"}),
    "tau doubled": (inj_tau_doubled, {"5", "6", "9", "lemma2.2_fixed_time", "lemma2.2_tau_dot"}),
    "phi + 1/10": (inj_phi_shifted, {"11", "lemma2.2_tau_dot", "lemma2.3a"}),
    "tau/x times (1 + x^2)": (inj_tau_over_x, {"6"}),
    "h with 2 lambda_s": (inj_h, {"21"}),
    "beta' without lambda_beta": (inj_beta_dot, {"15", "16"}),
    "tau couples the axes": (inj_tau_coupled, {"52"}),
    "sliding variable x1' - beta tau": (inj_sliding_variable, {"14"}),
    "law (20) with -k_s1": (inj_law20, {"20"}),
    "printed (20) with beta for beta'": (inj_law20_printed, {"20", "26", "44"}),
    "bound (4) halved": (lambda m: inj_bound4(m, A2), {"4", "lemma2.1_fixed_time"}),
    "bound (24) halved": (lambda m: inj_bound4(m, B2), {"24", "thm2.1a"}),
    "reconstructed exponent of (5) without the 2": (inj_exponent5, {"7", "lemma2.2_T1"}),
    "(11) not proved": (inj_11_not_proved, {"19"}),
    "s_m bracket [0.5, 1.2]": (inj_s_m_bracket, {"3", "s_m", "mu"}),
    "tau (mpmath) negated": (inj_tau_mp, {"8", "lemma2.2_T2", "29"}),
    "certificate checker rejects everything": (inj_checker, {"lemma2.3b"}),
    "zero test fails (II.A)": (lambda m: inj_zero(m, A2), {"2", "10", "g_inf"}),
    "zero test fails (II.B)": (lambda m: inj_zero(m, B2),
                               {"12", "13", "18", "17", "22", "23", "25", "thm2.1b", "27", "28", "30"}),
    "zero test fails (III)": (inj_zero3, {"31", "35", "42", "33", "34", "36", "38", "39", "40", "41", "43", "44", "45",
                                          "46", "47", "48", "49", "50", "51", "53", "sec3_asymptotic"}),
    "plant with -g": (inj_plant_gravity, {"31"}),
    "R_df from -u_f": (inj_desired_attitude, {"37"}),
    "attitude law without omega_d'": (inj_attitude_law, {"51"}),
    "position law is (44)": (inj_paper44, {"44"}),
    "R(q) with -2 eps eps'": (inj_Rq, {"33", "36", "45"}),
    "quaternion product with the cross product reversed": (inj_qmul, {"33", "48", "49"}),
    "S(w) transposed": (inj_Sk, {"34"}),
    "unit conversion off by 2": (inj_units, {"32", "sec4_units"}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_entries_notice_the_injected_fault(case, monkeypatch, shared_inputs):
    inject, ids = CASES[case]
    monkeypatch.setattr(N, "two_precisions", _fast_two_precisions)
    inject(monkeypatch)
    cert, design = shared_inputs
    out = {e["id"]: e for e in run_audit(AuditContext(phi_cert=cert, design=design), only=ids)}
    unchanged = {i: out[i]["status"] for i in ids if out[i]["status"] == EXPECTED[i]}
    assert not unchanged, (case, unchanged, {i: out[i]["detail"][:200] for i in unchanged})


def test_every_entry_is_covered():
    covered = set().union(*(ids for _, ids in CASES.values()))
    assert covered | NOT_CHECKABLE == set(EQUATION_IDS + CLAIM_IDS), sorted(set(EQUATION_IDS + CLAIM_IDS) - covered)
