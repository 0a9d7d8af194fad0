"""The rules a controller's parameters must satisfy: one definition for the scenario loader and the C check.

Each rule is data: a comparison ``lhs op rhs`` of two expressions over the members of the
parameter struct (:class:`Expr`: members, constants, + - *, abs), the member it names when it is
broken, its text and where it comes from (an equation of the paper, or physics).  The same rule
objects are

* evaluated by the scenario loader (:func:`fxtsym.scenarios.loader.load`, on the parameters the
  scenario gives the controller) -- a broken rule is a :class:`~fxtsym.core.errors.ScenarioError`;
* rendered into C by the code generator (:mod:`fxtsym.codegen.capi`): ``fxt_quav_params_check``
  returns the first broken rule and member, and ``fxt_quav_reset``, ``fxt_quav_step`` and
  ``fxt_quav_mix`` refuse parameters that break one (status ``FXT_ERR_PARAMS``, the safe command).

:meth:`Rule.holds` evaluates a rule in double, or in float32 with the C's order of operations (the
rendered C is fully parenthesised in the same order, and C99 without -ffp-contract contracts
nothing), so that the loader, the double C and the float C agree bit for bit on every input.

What is checked (:func:`for_layout` picks the rules whose members a layout has):

* the vehicle: mass > 0, gravity > 0; the inertia symmetric (to 1e-9 of its diagonal), positive
  definite (Sylvester's criterion: the three leading minors > 0) and a rigid body's: every principal
  moment at most the sum of the other two, within :data:`INERTIA_TRIANGLE_TOLERANCE` (2%) for
  measurement rounding.  The triangle inequality is checked without eigenvalues: the principal
  moments l_i satisfy l_i <= (1 + tol)(l_j + l_k) for all i iff the matrix c tr(J) I - J with
  c = (1 + tol)/(2 + tol) is positive semidefinite (its eigenvalues are c(l_1 + l_2 + l_3) - l_i),
  i.e. iff the coefficients of its characteristic polynomial (trace, sum of the 2x2 principal
  minors, determinant) are >= 0.  Without the tolerance (c = 1/2) the same test is
  :data:`WARNINGS`: the loader warns about a violation within the tolerance (RotorPy's Crazyflie:
  Izz = 2.89e-5 is 1.05% above Ixx + Iyy = 2.86e-5), the C accepts it silently.
* the paper's conditions that do not depend on the disturbance: (7)/(17) lambda_x1 > 1.5/tanh(1),
  Lemma 2.3 b) phi_lambda_x1 > 0 (proved for lambda in [1/tanh(1) - 1/2, :data:`LAMBDA_PHI_MAX`]
  by ``fxtsym.verification.certificate``; phi is evaluated with lambda_x1 in (20)), (22) lambda_s >
  1/tanh(1), (23) k_s1 > 0 and k_s > 0, (16) beta_M > beta_m > 0, (15) lambda > 0, (7) on (53)
  lambda_omega > 1.5/tanh(1), k_eps > 0 (50), gamma > 0 (40), K0 > 0 (51), the differentiator's
  L, lambda0, lambda1 > 0 and omega_d_dot_cutoff >= 0.  (23)'s k_s > delta_s/mu_s and (8) on (53)
  depend on the disturbance bounds: ``fxtsym verify`` reports them, nothing refuses them.
* the practical variant's limits (P1-P10 of :mod:`.practical`), the hover thrust inside its
  collective range (with the rotors: m g B_i0 inside (f_min + h, f_max - h) for every rotor i);
* the rotors (n of them, :func:`rotor_rules`): 0 <= f_min < f_max, k_f >= 0; the geometry: the rotors
  make every direction of thrust and torque, i.e. the 4 x n allocation A of :mod:`.rotors` has rank
  4, checked as A B = I for the parameter ``rotor_pinv`` = B (entry (j, k) within
  :data:`PINV_TOLERANCE` |a_j| |b_k|, squared; no B exists for a rank-deficient A),
  B A symmetric for n > 4 (B is then the Moore-Penrose pseudo-inverse, the one the mixer is defined with;
  for n = 4, A B = I already makes B = A^-1), and
  A well conditioned: sqrt(sum_j |a_j|^2 |b_j|^2 / 4) <= :data:`GEOMETRY_MAX_CONDITION` (a_j the rows
  of A, b_j the columns of B: the Frobenius condition number of A with its rows normalised, over
  its minimum 4; invariant to the units of the rows; 1 when the rows are orthogonal, as for the '+'
  and 'x' layouts with alternating spins); each rotor's hover thrust m g B_i0 inside (f_min, f_max)
  (n f_max > m g > n f_min for the symmetric layouts; it implies B_i0 > 0).

* the ranges every number of a scenario must lie in (:data:`PARAM_RANGE`, [1e-9, 1e9] in magnitude, for the
  float C and the simulator): each positive member in the range, each non-negative one 0 or in the range,
  the rotors' yaw moments in the range in magnitude, the inertia's principal moments in the range (the
  matrix J - 1e-9 I and 1e9 I - J positive semidefinite, by the coefficients of their characteristic
  polynomials as for the triangle inequality); and each switch (:data:`FLAGS`) exactly 0 or 1.  So the
  C check, the binding and the loader decide every value the same way: there is no number the loader
  refuses and the C accepts (e.g. ``mass = 5e-324``, a switch at 0.5).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Expr", "P", "K", "fabs", "nonzero_or", "Rule", "RULES", "WARNINGS", "for_layout", "first_broken",
           "values_of", "INERTIA_TRIANGLE_TOLERANCE", "LAMBDA_17", "LAMBDA_22", "LAMBDA_PHI_MAX", "SYMMETRY_TOLERANCE",
           "PINV_TOLERANCE", "GEOMETRY_MAX_CONDITION", "offsets", "rotor_rules", "PARAM_RANGE", "POSITIVE",
           "NONNEGATIVE", "MAGNITUDE", "FLAGS"]

TANH1 = math.tanh(1.0)
#: (7)/(17): lambda >= (theta/2 + 1)/tanh(1) for some theta > 1, i.e. lambda > 1.5/tanh(1)
LAMBDA_17 = 1.5 / TANH1
#: (2)/(22): lambda > theta/tanh(1) for some theta > 1, i.e. lambda > 1/tanh(1)
LAMBDA_22 = 1.0 / TANH1
#: phi_lambda > 0 on R is proved for lambda in [1/tanh(1) - 1/2, 8.1344] (certify_phi(8.1344); the
#: supremum of the positivity window is 8.13442268..., excluded)
LAMBDA_PHI_MAX = 8.1344
#: principal moments may break the triangle inequality by this fraction (rounding of measured values)
INERTIA_TRIANGLE_TOLERANCE = 0.02
#: |J_ij - J_ji| <= this * (|J_00| + |J_11| + |J_22|)
SYMMETRY_TOLERANCE = 1e-9
#: |(A B)_jk - delta_jk| <= this |a_j| |b_k| and |(B A)_il - (B A)_li| <= this (|B_i| |A_l| + ...) (Cauchy-Schwarz
#: scales; float C: the rounding of B and of the sums is below 1e-6 of them for n <= 16 rotors)
PINV_TOLERANCE = 1e-5
#: the largest condition sqrt(sum_j |a_j|^2 |b_j|^2 / 4) of the allocation (1: orthogonal rows)
GEOMETRY_MAX_CONDITION = 10.0
#: every positive parameter (masses, gains, rates, bounds) and each inertia eigenvalue, in magnitude (the
#: loader's range of every number of a scenario, for the float C and the simulator)
PARAM_RANGE = (1e-9, 1e9)
#: members > 0 in a scenario: each entry in PARAM_RANGE
POSITIVE = ("mass", "gravity", "lambda_x1", "lambda_s", "k_s1", "K_s", "beta_m", "beta_M", "lambda_beta",
            "lambda_omega", "k_eps", "gamma", "K0", "diff_L", "diff_lambda0", "diff_lambda1", "position_boundary",
            "error_margin", "s_cap", "max_tilt", "attitude_rate_margin", "attitude_s_margin", "rotor_thrust_max",
            "k_x_per_mass", "k_v_per_mass", "k_R", "k_Omega", "kappa_x1", "a_x1", "x1_floor")
#: members >= 0 in a scenario: each entry 0 or in PARAM_RANGE
NONNEGATIVE = ("omega_d_dot_cutoff", "error_linear", "thrust_headroom", "attitude_rate_linear", "attitude_s_linear",
               "rotor_thrust_min", "rotor_k_f", "reference_derivative_cutoff", "integral_gain", "integral_limit")
#: members of either sign: each entry in PARAM_RANGE in magnitude (rotor_yaw = spin c_tau_f, one per rotor)
MAGNITUDE = ("rotor_yaw",)
#: switches: each exactly 0 or 1 (the law reads them as > 0.5)
FLAGS = ("diff_velocity_aided", "use_eq39", "thrust_norm", "desired_rates_model")


# ----------------------------------------------------------------------------- expressions
@dataclass(frozen=True)
class Expr:
    """An expression over parameter members: ("p", name, i), ("c", value), (op, a, b) for + - *, ("abs", a),
    ("nz", a, b): a if a != 0, else b."""

    op: str
    args: tuple

    def __add__(self, o):
        return Expr("+", (self, _e(o)))

    def __radd__(self, o):
        return Expr("+", (_e(o), self))

    def __sub__(self, o):
        return Expr("-", (self, _e(o)))

    def __rsub__(self, o):
        return Expr("-", (_e(o), self))

    def __mul__(self, o):
        return Expr("*", (self, _e(o)))

    def __rmul__(self, o):
        return Expr("*", (_e(o), self))

    def __gt__(self, o):
        return (self, ">", _e(o))

    def __ge__(self, o):
        return (self, ">=", _e(o))

    def __lt__(self, o):
        return (self, "<", _e(o))

    def __le__(self, o):
        return (self, "<=", _e(o))

    __hash__ = object.__hash__

    def members(self) -> set:
        if self.op == "p":
            return {self.args[0]}
        if self.op == "c":
            return set()
        return set().union(*(a.members() for a in self.args))

    def value(self, vals, f32: bool):
        """The value at ``vals`` ({member: [floats]}), in double or, with ``f32``, float32 arithmetic."""
        op, a = self.op, self.args
        if op == "p":
            v = vals[a[0]][a[1]]
            return np.float32(v) if f32 else float(v)
        if op == "c":
            return np.float32(a[0]) if f32 else float(a[0])
        if op == "abs":
            return abs(a[0].value(vals, f32))
        x, y = a[0].value(vals, f32), a[1].value(vals, f32)
        if op == "nz":
            return x if x != 0 else y
        with np.errstate(all="ignore"):
            if op == "+":
                return x + y
            if op == "-":
                return x - y
            return x * y

    def c(self, offs, literal, fabs_name: str) -> str:
        """C text, constants by ``literal``; members as ``p[k]`` (the packed parameter vector) when ``offs``
        is a dict of offsets, or as ``offs(name, i)`` when it is a callable (e.g. struct members)."""
        op, a = self.op, self.args
        if op == "p":
            return offs(a[0], a[1]) if callable(offs) else f"p[{offs[a[0]] + a[1]}]"
        if op == "c":
            return literal(a[0])
        if op == "abs":
            return f"{fabs_name}({a[0].c(offs, literal, fabs_name)})"
        if op == "nz":
            x, y = a[0].c(offs, literal, fabs_name), a[1].c(offs, literal, fabs_name)
            return f"(({x} != {literal(0.0)}) ? {x} : {y})"
        return f"({a[0].c(offs, literal, fabs_name)} {op} {a[1].c(offs, literal, fabs_name)})"

    def text(self) -> str:
        op, a = self.op, self.args
        if op == "p":
            return a[0] if a[1] == 0 else f"{a[0]}[{a[1]}]"
        if op == "c":
            return f"{a[0]:.12g}"
        if op == "abs":
            return f"|{a[0].text()}|"
        if op == "nz":
            return f"({a[0].text()} if {a[0].text()} != 0 else {a[1].text()})"
        return f"({a[0].text()} {op} {a[1].text()})"


def _e(x) -> Expr:
    return x if isinstance(x, Expr) else K(x)


def P(name: str, i: int = 0) -> Expr:
    """Entry ``i`` of the parameter member ``name``."""
    return Expr("p", (name, int(i)))


def K(value) -> Expr:
    return Expr("c", (float(value),))


def fabs(x) -> Expr:
    return Expr("abs", (_e(x),))


def nonzero_or(x, y) -> Expr:
    """``x`` where it is not 0, else ``y`` (for "0 or in a range")."""
    return Expr("nz", (_e(x), _e(y)))


def _sum(terms):
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


# ----------------------------------------------------------------------------- rules
_OPS = {">": lambda x, y: x > y, ">=": lambda x, y: x >= y, "<": lambda x, y: x < y, "<=": lambda x, y: x <= y}


@dataclass(frozen=True)
class Rule:
    """``lhs op rhs`` over parameter members; broken when the comparison is false (so NaN breaks it)."""

    id: str
    test: tuple                 # (lhs Expr, op, rhs Expr)
    text: str                   # the rule, for people
    source: str                 # where it comes from: "physics", "(16)", "P4", ...
    member: str                 # the member a broken rule names
    entry: int = 0              # its entry (inertia row-major, rotor i)
    kind: str = "physics"       # "physics" | "gain" (a gain condition of the paper) | "limit" (practical)

    @property
    def members(self) -> set:
        lhs, _, rhs = self.test
        return lhs.members() | rhs.members()

    def holds(self, vals, precision: str = "double") -> bool:
        lhs, op, rhs = self.test
        f32 = precision == "float"
        return bool(_OPS[op](lhs.value(vals, f32), rhs.value(vals, f32)))

    def c_condition(self, offs, literal, fabs_name) -> str:
        lhs, op, rhs = self.test
        return f"{lhs.c(offs, literal, fabs_name)} {op} {rhs.c(offs, literal, fabs_name)}"


def _J(i, j):
    return P("inertia", 3 * i + j)


def _det3(m):
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))


def _triangle_rules(tol: float, prefix: str, what: str) -> list:
    """c tr(J) I - J positive semidefinite, c = (1 + tol)/(2 + tol) (module docstring): the coefficients of its
    characteristic polynomial, e1 = trace, e2 = the sum of its 2x2 principal minors, e3 = det, are >= 0 (a
    symmetric matrix has real eigenvalues, all >= 0 iff e1, e2, e3 >= 0)."""
    c = (1 + tol) / (2 + tol)
    S = c * (_J(0, 0) + _J(1, 1) + _J(2, 2))
    M = [[(S - _J(i, j)) if i == j else (K(0.0) - _J(i, j)) for j in range(3)] for i in range(3)]
    e1 = M[0][0] + M[1][1] + M[2][2]
    e2 = _sum([M[i][i] * M[j][j] - M[i][j] * M[j][i] for i, j in ((0, 1), (0, 2), (1, 2))])
    txt = (f"the principal moments satisfy the triangle inequality of a rigid body{what}: "
           f"{c:.6g} tr(J) I - J is positive semidefinite")
    return [Rule(f"{prefix}_e1", e1 >= 0, txt, "physics", "inertia", 8),
            Rule(f"{prefix}_e2", e2 >= 0, txt, "physics", "inertia", 8),
            Rule(f"{prefix}_e3", _det3(M) >= 0, txt, "physics", "inertia", 8)]


def _vehicle_rules() -> list:
    diag = fabs(_J(0, 0)) + fabs(_J(1, 1)) + fabs(_J(2, 2))
    out = [Rule("mass", P("mass") > 0, "mass > 0", "physics", "mass"),
           Rule("gravity", P("gravity") > 0, "gravity > 0", "physics", "gravity")]
    for i, j in ((0, 1), (0, 2), (1, 2)):
        out.append(Rule(f"inertia_symmetric_{i}{j}", fabs(_J(i, j) - _J(j, i)) <= SYMMETRY_TOLERANCE * diag,
                        f"the inertia is a symmetric matrix (|J_ij - J_ji| <= {SYMMETRY_TOLERANCE:g} of its diagonal)",
                        "physics", "inertia", 3 * i + j))
    pd = "the inertia is positive definite (its leading minors are > 0)"
    out += [Rule("inertia_pd_1", _J(0, 0) > 0, pd, "physics", "inertia", 0),
            Rule("inertia_pd_2", _J(0, 0) * _J(1, 1) - _J(0, 1) * _J(1, 0) > 0, pd, "physics", "inertia", 4),
            Rule("inertia_pd_3", _det3([[_J(i, j) for j in range(3)] for i in range(3)]) > 0, pd, "physics",
                 "inertia", 8)]
    out += _triangle_rules(INERTIA_TRIANGLE_TOLERANCE, "inertia_triangle",
                           f" within {100 * INERTIA_TRIANGLE_TOLERANCE:g}% (rounding of measured values)")
    return out


def _gain_rules() -> list:
    def pos(name, src, what="", n=1):
        return [Rule(f"{name}_positive" + (f"_{i}" if n > 1 else ""), P(name, i) > 0, f"{name} > 0{what}", src, name, i,
                     "gain") for i in range(n)]
    out = [Rule("lambda_x1_17", P("lambda_x1") > LAMBDA_17,
                f"(17): lambda_x1 > 1.5/tanh(1) = {LAMBDA_17:.6g} (lambda_x1 >= (theta_x1/2 + 1)/tanh(1) for some "
                f"theta_x1 > 1)", "(7), (17)", "lambda_x1", kind="gain"),
           Rule("lambda_x1_phi", P("lambda_x1") <= LAMBDA_PHI_MAX,
                f"lambda_x1 <= {LAMBDA_PHI_MAX:g}: phi_lambda_x1 > 0 on R (Lemma 2.3 b), proved up to {LAMBDA_PHI_MAX:g}; "
                f"it fails beyond 8.13442268...)", "Lemma 2.3 b)", "lambda_x1", kind="gain"),
           Rule("lambda_s_22", P("lambda_s") > LAMBDA_22,
                f"(22): lambda_s > 1/tanh(1) = {LAMBDA_22:.6g} (lambda_s > theta_s/tanh(1) for some theta_s > 1)",
                "(22)", "lambda_s", kind="gain")]
    out += pos("k_s1", "(23)")
    out += pos("K_s", "(23)", " (the gains k_s)", 3)
    out += [Rule("beta_m_positive", P("beta_m") > 0, "(16): beta_m > 0", "(16)", "beta_m", kind="gain"),
            Rule("beta_M_16", P("beta_M") > P("beta_m"), "(16): beta_M > beta_m", "(16)", "beta_M", kind="gain")]
    out += pos("lambda_beta", "(15)", " (the rate of beta(t))")
    out += [Rule("lambda_omega_7", P("lambda_omega") > LAMBDA_17,
                 f"(7) on (53): lambda_omega > 1.5/tanh(1) = {LAMBDA_17:.6g}", "(7) on (53)", "lambda_omega", kind="gain")]
    out += pos("k_eps", "(50)")
    out += pos("gamma", "(40)", " (the filter's cut-off)")
    out += pos("K0", "(51)", " (K0 positive definite)", 3)
    out += pos("diff_L", "differentiator", " (Levant's bound L)")
    out += pos("diff_lambda0", "differentiator")
    out += pos("diff_lambda1", "differentiator")
    out += [Rule("omega_d_dot_cutoff_nonneg", P("omega_d_dot_cutoff") >= 0, "omega_d_dot_cutoff >= 0",
                 "omega_d' filter", "omega_d_dot_cutoff", kind="gain")]
    return out


def _practical_rules() -> list:
    def r(id_, test, text, src, member):
        return Rule(id_, test, text, src, member, kind="limit")
    return [
        r("position_boundary", P("position_boundary") > 0, "position_boundary > 0", "P1", "position_boundary"),
        r("error_linear", P("error_linear") >= 0, "error_linear >= 0", "P2", "error_linear"),
        r("error_margin", P("error_margin") > 0, "error_margin > 0", "P2", "error_margin"),
        r("s_cap", P("s_cap") > 0, "s_cap > 0", "P3", "s_cap"),
        r("thrust_headroom_nonneg", P("thrust_headroom") >= 0, "thrust_headroom >= 0", "P4", "thrust_headroom"),
        r("thrust_headroom_half", P("thrust_headroom") < 0.5,
          "thrust_headroom < 0.5 (a fraction of each rotor's range kept for torque)", "P4", "thrust_headroom"),
        r("max_tilt_positive", P("max_tilt") > 0, "max_tilt > 0 (a tilt limit in (0, 90) degrees)", "P4", "max_tilt"),
        r("max_tilt_below_90", P("max_tilt") < math.pi / 2, "max_tilt < pi/2 (a tilt limit in (0, 90) degrees)", "P4",
          "max_tilt"),
        r("attitude_rate_linear", P("attitude_rate_linear") >= 0, "attitude_rate_linear >= 0", "P7",
          "attitude_rate_linear"),
        r("attitude_rate_margin", P("attitude_rate_margin") > 0, "attitude_rate_margin > 0", "P7",
          "attitude_rate_margin"),
        r("integral_gain", P("integral_gain") >= 0, "integral_gain >= 0 (0: off)", "P10", "integral_gain"),
        r("integral_limit", P("integral_limit") >= 0, "integral_limit >= 0", "P10", "integral_limit"),
    ]


def _pinv(i, j, n):
    """Entry (i, j) of the pseudo-inverse B (n x 4) in the parameter ``rotor_pinv`` (column j contiguous)."""
    return P("rotor_pinv", j * n + i)


def _alloc_rows(n):
    """The rows of the allocation matrix A (:mod:`.rotors`) as expressions: 1, y_i, -x_i, k_i."""
    return [[K(1.0)] * n, [P("rotor_y", i) for i in range(n)], [K(0.0) - P("rotor_x", i) for i in range(n)],
            [P("rotor_yaw", i) for i in range(n)]]


def _rotor_rules(n: int) -> list:
    """The rotor rules of an airframe with n rotors (module docstring: the rotors)."""
    weight = P("mass") * P("gravity")
    out = [
        Rule("rotor_thrust_min", P("rotor_thrust_min") >= 0, "rotor_thrust_min >= 0", "rotors", "rotor_thrust_min"),
        Rule("rotor_thrust_range", P("rotor_thrust_max") > P("rotor_thrust_min"), "rotor_thrust_max > rotor_thrust_min",
             "rotors", "rotor_thrust_max"),
        Rule("rotor_k_f", P("rotor_k_f") >= 0, "rotor_k_f >= 0 (0: unknown)", "rotors", "rotor_k_f"),
    ]
    A = _alloc_rows(n)
    rank = ("the rotors make every direction of thrust and torque: A rotor_pinv = I, A the 4 x n allocation of the "
            "rotor positions and spins (rank 4) and rotor_pinv its pseudo-inverse")
    row2 = [_sum([x * x for x in A[j]]) for j in range(4)]                       # |a_j|^2
    col2 = [_sum([_pinv(i, k, n) * _pinv(i, k, n) for i in range(n)]) for k in range(4)]   # |b_k|^2
    tol2 = PINV_TOLERANCE * PINV_TOLERANCE
    for j in range(4):
        for k in range(4):
            e = _sum([A[j][i] * _pinv(i, k, n) for i in range(n)]) - (1.0 if j == k else 0.0)
            # |a_j . b_k - delta_jk| <= tol |a_j| |b_k| (Cauchy-Schwarz scale; squared: no square root in the rules)
            out.append(Rule(f"rotor_rank_{j}{k}", e * e <= tol2 * row2[j] * col2[k], rank, "rotors", "rotor_pinv",
                            k * n))
    sym = ("rotor_pinv is the pseudo-inverse of the allocation (rotor_pinv A is symmetric: the rotor thrusts of least "
           "norm for each wrench)")
    brow2 = [_sum([_pinv(i, j, n) * _pinv(i, j, n) for j in range(4)]) for i in range(n)]   # |B_i,:|^2
    acol2 = [_sum([A[j][i] * A[j][i] for j in range(4)]) for i in range(n)]               # |A_:,i|^2
    for i in range(n if n > 4 else 0):          # n = 4: A is square and A B = I makes B = A^-1 (B A = I)
        for m in range(i + 1, n):
            d = _sum([_pinv(i, j, n) * A[j][m] for j in range(4)]) - _sum([_pinv(m, j, n) * A[j][i] for j in range(4)])
            out.append(Rule(f"rotor_pinv_sym_{i}_{m}", d * d <= tol2 * (brow2[i] * acol2[m] + brow2[m] * acol2[i]), sym,
                            "rotors", "rotor_pinv", i))
    cond = _sum([row2[j] * col2[j] for j in range(4)])
    out.append(Rule("rotor_condition", cond <= 4 * GEOMETRY_MAX_CONDITION ** 2,
                    f"the allocation is well conditioned: sqrt(sum_j |a_j|^2 |b_j|^2 / 4) <= {GEOMETRY_MAX_CONDITION:g} "
                    f"(a_j the rows of A, b_j the columns of rotor_pinv; 1 for orthogonal rows, the '+' and 'x' "
                    f"layouts)", "rotors", "rotor_pinv"))
    for i in range(n):
        out.append(Rule(f"rotor_lift_{i}", weight * _pinv(i, 0, n) < P("rotor_thrust_max"),
                        "the rotors can lift the vehicle: each rotor's hover thrust m g rotor_pinv[i, 0] < "
                        "rotor_thrust_max (f_max n > m g for the '+' and 'x' layouts)", "rotors", "rotor_thrust_max"))
    for i in range(n):
        out.append(Rule(f"rotor_hover_{i}", P("rotor_thrust_min") < weight * _pinv(i, 0, n),
                        "the vehicle must be able to hover: each rotor's hover thrust m g rotor_pinv[i, 0] > "
                        "rotor_thrust_min (f_min n < m g for the '+' and 'x' layouts)", "rotors", "rotor_thrust_min"))
    h = P("thrust_headroom") * (P("rotor_thrust_max") - P("rotor_thrust_min"))
    coll = ("the collective range max_i (f_min + h (f_max - f_min))/b_i .. min_i (f_max - h (f_max - f_min))/b_i "
            "(b = rotor_pinv[:, 0]; n (f_min + h ..) .. n (f_max - h ..) for the '+' and 'x' layouts) contains the "
            "hover thrust m g")
    for i in range(n):
        out.append(Rule(f"collective_low_{i}", P("rotor_thrust_min") + h < weight * _pinv(i, 0, n), coll, "P4",
                        "thrust_headroom", kind="limit"))
        out.append(Rule(f"collective_high_{i}", weight * _pinv(i, 0, n) < P("rotor_thrust_max") - h, coll, "P4",
                        "thrust_headroom", kind="limit"))
    return out


#: the sizes of the vector members the range rules cover (others: 1; rotor_yaw: one per rotor, rotor_rules)
_ENTRIES = {"K_s": 3, "K0": 3}


def _implied(name: str, i: int, bound: float, op: str) -> bool:
    """True if a rule of the vehicle, the gains or the practical limits already bounds entry i of ``name`` by a
    constant at least as tight (e.g. lambda_x1 > 1.97 implies lambda_x1 >= 1e-9): the range rule is left out
    (the decision is the same; the C is smaller)."""
    for r in _vehicle_rules() + _gain_rules() + _practical_rules():
        lhs, rop, rhs = r.test
        if not (lhs.op == "p" and lhs.args == (name, i) and rhs.op == "c"):
            continue
        c = rhs.args[0]
        if op == ">=" and rop in (">", ">=") and c >= bound:
            return True
        if op == "<=" and rop in ("<", "<=") and c <= bound:
            return True
    return False


def _range_rules(names=POSITIVE + NONNEGATIVE, entries=None) -> list:
    """The loader's ranges on the parameters (module docstring), as rules: one definition for all three; the
    switches and the inertia's principal moments with them when ``names`` is the default."""
    lo, hi = PARAM_RANGE
    rng = f"[{lo:g}, {hi:g}]"
    sizes = dict(_ENTRIES, **(entries or {}))
    out = []
    for name in names:
        for i in range(sizes.get(name, 1)):
            tag = f"{name}_range" + (f"_{i}" if name in sizes else "")
            x = P(name, i)
            if name in NONNEGATIVE:
                low, text = nonzero_or(x, lo) >= lo, f"{name} is 0 or in {rng}"
            elif name in MAGNITUDE:
                low, text, x = fabs(x) >= lo, f"|{name}| in {rng}", fabs(x)
            else:
                low, text = x >= lo, f"{name} in {rng}"
            text += " (the range of every number of a scenario, for the float C)"
            if not _implied(name, i, lo, ">="):
                out.append(Rule(f"{tag}_low", low, text, "range", name, i))
            if not _implied(name, i, hi, "<="):
                out.append(Rule(f"{tag}_high", x <= hi, text, "range", name, i))
    if names != POSITIVE + NONNEGATIVE:
        return out
    for name in FLAGS:
        f = P(name)
        text = f"{name} is 0 or 1 (a switch)"
        out += [Rule(f"{name}_switch_low", f * (f - 1) >= 0, text, "switch", name),
                Rule(f"{name}_switch_high", f * (f - 1) <= 0, text, "switch", name)]
    J = [[_J(i, j) for j in range(3)] for i in range(3)]
    for tag, M in (("low", [[(J[i][j] - lo) if i == j else J[i][j] for j in range(3)] for i in range(3)]),
                   ("high", [[(K(hi) - J[i][j]) if i == j else (K(0.0) - J[i][j]) for j in range(3)]
                             for i in range(3)])):
        e1 = M[0][0] + M[1][1] + M[2][2]
        e2 = _sum([M[i][i] * M[j][j] - M[i][j] * M[j][i] for i, j in ((0, 1), (0, 2), (1, 2))])
        text = f"the principal moments of the inertia lie in {rng} kg m^2 (M^-1 enters the simulator and the float C)"
        out += [Rule(f"inertia_range_{tag}_e1", e1 >= 0, text, "range", "inertia", 8),
                Rule(f"inertia_range_{tag}_e2", e2 >= 0, text, "range", "inertia", 8),
                Rule(f"inertia_range_{tag}_e3", _det3(M) >= 0, text, "range", "inertia", 8)]
    return out


_ROTOR_RULES: dict = {}


def rotor_rules(n: int) -> tuple:
    """The rotor rules for n rotors (cached), with the range of each rotor's yaw moment."""
    if n not in _ROTOR_RULES:
        _ROTOR_RULES[n] = tuple(_rotor_rules(n) + _range_rules(MAGNITUDE, {"rotor_yaw": n}))
    return _ROTOR_RULES[n]


#: every rule, in the order they are checked (the first broken one is reported)
_BASE_RULES: tuple = tuple(_vehicle_rules() + _gain_rules() + _practical_rules() + _range_rules())
#: every rule of a four-rotor airframe (:func:`for_layout` takes the rotor rules of the layout's n)
RULES: tuple = _BASE_RULES + rotor_rules(4)
#: rules the loader only warns about (the C does not check them): the exact triangle inequality
WARNINGS: tuple = tuple(_triangle_rules(0.0, "inertia_triangle_exact", ""))


def for_layout(params_fields, extra=()) -> list:
    """The rules (RULES, then ``extra``) whose members all exist in a parameter layout ((name, size), ...)."""
    sizes = dict((n, k) for n, k in params_fields)
    out = []
    rot = rotor_rules(sizes["rotor_x"]) if "rotor_x" in sizes else ()
    for r in _BASE_RULES + rot + tuple(extra):
        if r.members <= set(sizes) and r.member in sizes:
            out.append(r)
    return out


def values_of(params_fields, vec) -> dict:
    """{member: [floats]} of a flat parameter vector in layout order."""
    out, i = {}, 0
    for n, k in params_fields:
        out[n] = [float(x) for x in vec[i:i + k]]
        i += k
    return out


def offsets(params_fields) -> dict:
    """{member: index of its first entry in the packed parameter vector}."""
    out, i = {}, 0
    for n, k in params_fields:
        out[n] = i
        i += k
    return out


def first_broken(rules, vals, precision: str = "double"):
    """The first rule of ``rules`` that ``vals`` ({member: [floats]}) break, or None."""
    for r in rules:
        if not r.holds(vals, precision):
            return r
    return None
