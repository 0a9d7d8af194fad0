"""The fixed-time variant F1 (fxtsym.quadrotor.fixed_time): its surface and slope are what the docstring says,
(20) still cancels the derivative of the new s, and the generated controller flies the paper's scenario."""
import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from conftest import require_tool
from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.core import scalar as SC
from fxtsym.quadrotor import controller as C, fixed_time as FT
from fxtsym.sim import engine as E
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.metrics import metrics

FT_PATH = S.shipped("paper_section4_fixed_time")
FTS = S.load(FT_PATH)


def test_sigma_slope_is_the_exact_derivative_of_sigma():
    x = sp.Symbol("x", positive=True)
    lam, kap, a = sp.Rational(3), sp.Rational(1), sp.Rational(1, 2)
    sig = FT.sigma(x, lam, kap, a, SC.SYMPY)
    slope = FT.sigma_slope(x, lam, kap, a, 0, SC.SYMPY)
    for xv in (sp.Rational(1, 1000), sp.Rational(1, 3), sp.Rational(7, 5), sp.Integer(4)):
        d = sp.diff(sig, x).subs(x, xv).evalf(30)
        assert abs(d - slope.subs(x, xv).evalf(30)) < 1e-20


def test_casadi_forms_match_sympy_and_are_finite_everywhere():
    x = ca.SX.sym("x")
    for B, tol in ((SC.CASADI_DOUBLE, 1e-12), (SC.CASADI_FLOAT, 1e-5)):
        F = ca.Function("f", [x], [FT.sigma(x, 3.0, 1.0, 0.5, B), FT.sigma_slope(x, 3.0, 1.0, 0.5, 1e-3, B)])
        for xv in (-2.0, -1e-2, 0.3, 1.5):
            s_ref = math.copysign(float(SC.tau(sp.Float(abs(xv), 30), 3).evalf()) + abs(xv) ** 0.5, xv)
            s, _ = (float(v) for v in F(xv))
            assert s == pytest.approx(s_ref, rel=tol)
        for xv in (0.0, 1e-300, -1e-30, 1e3, -1e30, 1e300):
            assert all(math.isfinite(float(v)) for v in F(xv))
        # below the floor the slope is held (F1.f): its value at the floor
        assert float(F(1e-6)[1]) == pytest.approx(float(F(1e-3)[1]) - float(SC.phi(sp.Float(1e-3), 3).evalf())
                                                  + float(SC.phi(sp.Float(1e-6), 3).evalf()), rel=1e-5)


def test_law_cancels_the_derivative_of_s():
    """(F1.20) in (19): s' = -k_s sign(s) h(s) - k_s1 beta phi sign(s) + d, checked at sample points (f = 0, g = 1)."""
    from fxtsym.core.general import SlidingGains, law20
    g = SlidingGains(k_s=1.5, k_s1=0.1, lambda_s=3.0, lambda_x1=3.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)
    P = {"lambda_x1": 3.0, "kappa_x1": 1.0, "a_x1": 0.5, "x1_floor": 1e-12}
    B = SC.CASADI_DOUBLE
    x1, x1d, t = ca.SX.sym("x1"), ca.SX.sym("x1d"), ca.SX.sym("t")
    u, s = law20(0, 1, x1, x1d, t, g, B, FT.shaping(P, B))
    # s' along x1'' = u: ds/dx1 x1' + ds/dx1' u + ds/dt
    sdot = ca.jacobian(s, x1) * x1d + ca.jacobian(s, x1d) * u + ca.jacobian(s, t)
    sg = ca.sign(s)
    b = SC.beta(t, 1.0, 3.0, 2.0, B)
    want = -1.5 * sg * SC.h(s, 3.0, B) - 0.1 * b * SC.phi(x1, 3.0, B) * sg
    F = ca.Function("F", [x1, x1d, t], [sdot, want])
    for args in ((0.3, -0.2, 0.1), (-1.7, 0.5, 1.0), (2e-3, 0.01, 3.0), (-0.05, -1.0, 0.0)):
        a, b_ = (float(v) for v in F(*args))
        assert a == pytest.approx(b_, rel=1e-9, abs=1e-12)


def test_layout_and_defaults():
    lay = C.layout_for(FTS)
    names = [k for k, _ in lay["params"]]
    assert names[-3:] == ["kappa_x1", "a_x1", "x1_floor"] and "position_boundary" not in names
    vals = C.default_params(FTS)
    assert vals["kappa_x1"] == [0.1] and vals["a_x1"] == [0.75] and vals["x1_floor"] == [1e-6]
    # the paper's and the practical variant's layouts are unchanged
    assert C.layout("paper") == {k: list(v) for k, v in C.LAYOUT.items()}
    assert "kappa_x1" not in [k for k, _ in C.layout("practical")["params"]]


def test_limits_default_to_practical_on_the_rotor_vehicle():
    from fxtsym.campaigns.variants import dump_toml
    import tomllib
    data = tomllib.loads(S.shipped("paper_vehicle_practical").read_text())
    data["controller"] = {"variant": "fixed_time"}
    scn = S.from_dict(data)
    assert scn.fixed_time.limits == "practical"
    names = [k for k, _ in C.layout_for(scn)["params"]]
    assert "position_boundary" in names and {"kappa_x1", "a_x1", "x1_floor", "rotor_x"} <= set(names)
    assert dump_toml(data)


@pytest.mark.slow
def test_generated_fixed_time_controller_flies_the_paper_scenario(tmp_path):
    """slow: generates the C of the variant (~10 s) and flies 3 s through it."""
    require_tool("gcc", "gcc")
    out = tmp_path / "generated"
    generate(out, FT_PATH)
    art = load_artifacts(out)
    assert art.variant == "fixed_time"
    r = E.simulate(FTS, art, backend="c", duration=3.0)
    m = metrics(r)
    assert not m["diverged"] and np.all(r.status == 0)
    ep = np.linalg.norm(r.cmd("e_p"), axis=1)
    assert ep[r.t >= 1.5].max() < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("prec", ["double", "float"])
def test_generated_step_is_finite_for_hostile_finite_inputs(tmp_path, prec):
    """slow: compiles the variant's C with the sanitizers (~20 s) and steps it on 400 hostile records.

    Every finite input (errors at 0 and at the float/double range, where |e|^a and |e|^(a-1) are evaluated)
    with the default parameters gives FXT_OK and a finite command and state."""
    require_tool("gcc", "gcc")
    from fxtsym.codegen import build as B
    out = tmp_path / "generated"
    generate(out, FT_PATH)
    drv = B.Driver(B.compile_host(out, prec, tmp_path / f"asan_{prec}", sanitize=True), prec)
    lay = C.layout_for(FTS)
    P0 = np.array(C.params_vector(FTS), float)
    n = sum(C.size(k, lay) for k in ("state", "setpoint", "meas"))
    big = 1.7976931348623157e308 if prec == "double" else 3.4028234663852886e38
    hostile = np.array([0.0, -0.0, 1e-30, -1e-30, 1e-6, -1e-6, 1.0, -1.0, 1e3, -1e3, 1e6, -1e6, big, -big])
    rng = np.random.default_rng(21)
    try:
        for k in range(400):
            v = rng.uniform(-3, 3, n) if k % 2 else rng.choice(hostile, n)
            v[rng.integers(0, n, 4)] = rng.choice(hostile, 4)
            rec = list(P0) + list(v) + [float(rng.uniform(1e-4, 0.05))]
            if prec == "float":
                rec = [float(np.float32(x)) for x in rec]
            status, res = drv.call(6, rec)
            assert status == 0 and all(math.isfinite(x) for x in res), (k, status)
    finally:
        drv.close()


@pytest.mark.slow
@pytest.mark.qemu
def test_fixed_time_float_build_runs_on_the_m4f_like_the_host(tmp_path):
    """slow: builds the variant's float library for the Cortex-M4F (single precision only) and steps it on QEMU
    against the host float build (~30 s)."""
    from fxtsym.codegen import build as B
    require_tool("arm-none-eabi-gcc", "gcc-arm-none-eabi")
    require_tool("qemu-system-arm", "qemu-system-arm")
    out = tmp_path / "generated"
    generate(out, FT_PATH)
    B.check_single_precision(B.compile_m4f_objects(out, tmp_path / "objs"))
    elf = B.compile_m4f(out, tmp_path / "driver.elf")
    host = B.compile_host(out, "float", tmp_path / "host_float")
    lay = C.layout_for(FTS)
    P0 = [float(np.float32(x)) for x in C.params_vector(FTS)]
    n = sum(C.size(k, lay) for k in ("state", "setpoint", "meas"))
    rng = np.random.default_rng(5)
    recs = []
    for k in range(60):
        v = rng.uniform(-2, 2, n)
        v[rng.integers(0, n)] = 0.0                   # an error component at 0: |e|^a and its floored slope
        recs.append((6, P0 + [float(np.float32(x)) for x in v] + [1e-3]))
    q = B.run_batch(lambda f: B.run_qemu(elf, [str(f)]), recs, "float", tmp_path / "q")
    h = B.run_batch(host, recs, "float", tmp_path / "h")
    for (sq, oq), (sh, oh) in zip(q, h):
        assert sq == sh == 0
        assert np.allclose(oq, oh, rtol=1e-3, atol=1e-4)
