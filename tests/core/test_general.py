"""Section II.B: plant objects, the sliding variable (14), the law (20) and the closed loop (26)."""
import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from fxtsym.core import scalar as S
from fxtsym.core.errors import InputError, PlantError
from fxtsym.core.general import Plant, SlidingGains, control_law_function, law20, sliding_variable_function

from symcheck import is_zero  # noqa: E402

G = SlidingGains(k_s=1.5, k_s1=0.1, lambda_s=3.0, lambda_x1=3.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)


def _sdot_minus_26(f, g, use_law):
    """s' along (12)-(13) (computed by the chain rule from (14)) minus the right side of (26), on x1 > 0."""
    x1 = sp.Symbol("x1", positive=True)
    x2, x1dot, t, d1dot, d2 = sp.symbols("x2 x1dot t d1dot d2", real=True)
    gs = sp.symbols("k_s k_s1", positive=True)
    gains = SlidingGains.__new__(SlidingGains)
    object.__setattr__(gains, "__dict__", {})
    for n, v in zip(("k_s", "k_s1"), gs):
        object.__setattr__(gains, n, v)
    for n in ("lambda_s", "lambda_x1", "beta_m", "beta_M", "lambda_beta"):
        object.__setattr__(gains, n, sp.nsimplify(getattr(G, n)))
    fv, gv = f(x1, x2), g(x1, x2)
    u, s = use_law(fv, gv, x1, x1dot, t, gains, S.SYMPY)
    b = S.beta(t, gains.beta_m, gains.beta_M, gains.lambda_beta)
    tau = S.tau(x1, gains.lambda_x1)
    # (14): s = x1' + beta tau(x1); chain rule with x1'' = f + g u + d1' + d2 of (18)
    s_dot = (fv + gv * u + d1dot + d2) + sp.diff(b, t) * tau + b * sp.diff(tau, x1) * x1dot
    ss = sp.Symbol("s", real=True)
    rhs26 = (-gs[0] * sp.sign(ss) * S.h(ss, gains.lambda_s) + d1dot + d2
             - gs[1] * sp.sign(ss) * b * S.phi(x1, gains.lambda_x1)).subs(ss, s)
    return s_dot - rhs26


def test_closed_loop_26_for_a_nonlinear_plant():
    f = lambda a, b: -a**3 + sp.sin(b)
    g = lambda a, b: 2 + sp.cos(a)
    ok, worst = is_zero(_sdot_minus_26(f, g, law20))
    assert ok, worst


def test_plant_from_sympy_and_law_function():
    x1, x2 = sp.symbols("x1 x2", real=True)
    plant = Plant.from_sympy(-x1 + x2**2, 2 + sp.sin(x1), name="demo")
    assert plant.g_proof == "proved"
    F = control_law_function(plant)
    assert F.name_in() == ["x1", "x2", "x1_dot", "t", "k_s", "k_s1", "lambda_s", "lambda_x1", "beta_m", "beta_M",
                           "lambda_beta"]
    assert F.name_out() == ["u", "s"]
    args = dict(x1=0.3, x2=-0.2, x1_dot=-0.15, t=0.5, **G.as_dict())
    out = F(**args)
    # independent evaluation of (20) with the numeric API
    import fxtsym
    b = (3 - 1) * (1 - math.exp(-1.0)) + 1
    bd = 2 * 2 * math.exp(-1.0)
    s = -0.15 + b * float(fxtsym.tau(0.3, 3))
    f_, g_ = -0.3 + 0.04, 2 + math.sin(0.3)
    u = -(f_ + 1.5 * np.sign(s) * float(fxtsym.h(s, 3)) + b * float(fxtsym.phi(0.3, 3)) * (-0.15 + 0.1 * np.sign(s))
          + bd * float(fxtsym.tau(0.3, 3))) / g_
    assert float(out["s"]) == pytest.approx(s, rel=1e-13)
    assert float(out["u"]) == pytest.approx(u, rel=1e-13)
    S14 = sliding_variable_function()
    s14 = S14(x1=0.3, x1_dot=-0.15, t=0.5, **{k: v for k, v in G.as_dict().items() if k in S14.name_in()})
    assert float(s14["s"]) == pytest.approx(s, rel=1e-13)


def test_callable_plant():
    plant = Plant(f=lambda a, b: -a, g=lambda a, b: 1 + 0.5 * ca.tanh(b) ** 2, name="cb")
    assert plant.g_proof == "sampled"
    assert control_law_function(plant).n_out() == 2


def test_callable_g_identically_zero_is_refused_at_the_first_grid_point():
    """A callable g that is 0 everywhere (no sign change on the grid, only zeros): refused with PlantError
    naming the first grid point (-10, -10), not an IndexError."""
    with pytest.raises(PlantError, match=r"vanishes near x = \(-10, -10\)"):
        Plant(f=lambda a, b: -a, g=lambda a, b: 0 * a, name="zero")


@pytest.mark.parametrize("g_expr", ["0", "x1", "x2 - 1", "sin(x1)"])
def test_g_that_vanishes_is_refused(g_expr):
    with pytest.raises(PlantError, match="g"):
        Plant.from_sympy(sp.Integer(0), sp.sympify(g_expr))


def test_callable_g_zero_at_a_grid_point_is_named():
    with pytest.raises(PlantError, match="changes sign or vanishes near x = \\(0, 0\\)"):
        Plant(f=lambda a, b: a, g=lambda a, b: a * a + b * b, name="z")
    with pytest.raises(PlantError, match="changes sign or vanishes near x = \\(-10, 2.5\\)"):
        Plant(f=lambda a, b: a, g=lambda a, b: (b - 2.5) ** 2, name="z")


def test_function_names():
    assert sliding_variable_function().name() == "sliding_variable_14"
    x1, x2 = sp.symbols("x1 x2", real=True)
    assert control_law_function(Plant.from_sympy(-x1, 2 + sp.sin(x1), name="demo")).name() == "demo_law_20"


def test_g_vanishing_callable_is_refused():
    with pytest.raises(PlantError, match="sign|vanish"):
        Plant(f=lambda a, b: a, g=lambda a, b: a * b, name="bad")


def test_foreign_symbol_is_refused():
    with pytest.raises(PlantError, match="'y'"):
        Plant.from_sympy(sp.Symbol("y"), sp.Integer(1))


@pytest.mark.parametrize("field", ["k_s", "beta_m", "lambda_s"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_gains_must_be_positive_finite(field, value):
    kw = G.as_dict()
    kw[field] = value
    with pytest.raises(InputError, match=field):
        SlidingGains(**kw)


# ------------------------------------------------------------------------------------------------
# the plant check g(x) != 0 with g that vanishes between the sample points of a grid
# ------------------------------------------------------------------------------------------------

X1, X2 = sp.symbols("x1 x2", real=True)


@pytest.mark.parametrize("g_expr", [
    (X1 - sp.Rational(1, 10)) * (X1 - sp.Rational(1, 5)) + X2**2 / 100,    # < 0 on x1 in (0.1, 0.2) near x2 = 0
    (X2 - sp.Rational(1, 10)) * (X2 - sp.Rational(1, 5)) + X1**2 / 1000,     # the same across x2
    1 - sp.Rational(11, 10) * sp.exp(-400 * (X1 - sp.Rational(13, 100)) ** 2 - 400 * (X2 - sp.Rational(31, 10)) ** 2),
])
def test_sympy_g_crossing_zero_between_grid_points_is_refused(g_expr):
    # the 81 x 81 grid of [-10, 10]^2 has step 0.25; these g are positive at every grid point
    grid = np.linspace(-10, 10, 81)
    f = sp.lambdify((X1, X2), g_expr, "numpy")
    A, B = np.meshgrid(grid, grid)
    assert np.all(f(A, B) > 0)
    with pytest.raises(PlantError, match="changes sign or vanishes near"):
        Plant.from_sympy(X2, g_expr, name="narrow")


def test_callable_g_crossing_zero_between_grid_points_is_refused():
    grid = np.linspace(-10, 10, 81)
    assert np.all((grid - 0.1) * (grid - 0.2) > 0)
    with pytest.raises(PlantError, match="changes sign or vanishes near x = \\(0.15"):
        Plant(f=lambda a, b: -a, g=lambda a, b: (a - 0.1) * (a - 0.2) + 0 * b, name="cb")


def _point(msg):
    import re
    return [float(v) for v in re.search(r"x = \(([^,]+), ([^)]+)\)", msg).groups()]


def test_sympy_g_that_touches_zero_is_refused_near_the_zero():
    with pytest.raises(PlantError, match="could not be proved nonzero") as e:
        Plant.from_sympy(X2, (X1 - sp.Rational(3, 20)) ** 2 + (X2 - sp.Rational(1, 7)) ** 2, name="touch")
    a, b = _point(str(e.value))
    assert abs(a - 0.15) < 1e-4 and abs(b - 1 / 7) < 1e-4 and str(e.value).startswith("touch: g(x)")


def test_sympy_g_zero_at_a_box_centre_is_named():
    with pytest.raises(PlantError, match="vanishes \\(to working precision\\) at x = \\(0, 0\\)"):
        Plant.from_sympy(X2, X1 + X2)
    with pytest.raises(PlantError) as e:
        Plant.from_sympy(X2, X1 * X2 - sp.Rational(1, 4) + 0 * X2)       # one sign at the centre, the other nearby
    a, b = _point(str(e.value))
    assert (a * b - 0.25) * (-0.25) <= 0 or abs(a * b - 0.25) < 1e-9


def test_g_whose_sign_sympy_decides_is_proved():
    assert Plant.from_sympy(X2, 1 + X1**2 + X2**2).g_proof == "proved"
    assert Plant.from_sympy(X2, -2 - sp.exp(X1 + X2)).g_proof == "proved"


@pytest.mark.parametrize("g_expr,proof", [
    (2 + sp.cos(X1) * sp.sin(X2), "interval"),          # >= 1, SymPy's assumptions cannot tell
    ((X1 - X2) ** 2 + sp.cos(X1) / 10 + sp.Rational(1, 5), "interval"),
    (-3 - sp.tanh(X1 * X2), "interval"),
    (2 + sp.sin(X1), "proved"),
])
def test_g_that_does_not_vanish_is_accepted_with_its_guarantee(g_expr, proof):
    assert Plant.from_sympy(X2, g_expr).g_proof == proof


def test_g_without_an_interval_translation_falls_back_to_sampling():
    g = 2 + sp.Max(X1, X2) / 100                         # Max has no arb translation here
    assert Plant.from_sympy(X2, g).g_proof == "sampled"
    with pytest.raises(PlantError, match="changes sign or vanishes near"):
        Plant.from_sympy(X2, (X1 - sp.Rational(1, 10)) * (X1 - sp.Rational(1, 5)) + sp.Max(X2, 0) ** 2 / 100)


def test_g_with_a_pole_is_refused():
    with pytest.raises(PlantError, match="not finite|changes sign"):
        Plant.from_sympy(X2, 1 / (X1 - sp.Rational(1, 10)) + X2**2)
