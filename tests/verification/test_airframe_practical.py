"""fxtsym verify on an airframe with rotors: feasibility checks (named infeasibility) and the practical variant's bounds."""
import dataclasses

import mpmath as mp
import pytest

from fxtsym import scenarios as S
from fxtsym.verification import gains
from fxtsym.verification.airframe import airframe_checks
from fxtsym.verification.practical_bounds import practical_guarantees, tau_inverse_upper

PRAC = S.load(S.shipped("paper_vehicle_practical"))


@pytest.fixture(scope="module")
def bounds():
    return gains.disturbance_bounds(PRAC)


def _tau_mp(x, lam):
    """tau of (5) as reconstructed, in mpmath, written from the formula."""
    x, lam = mp.mpf(x), mp.mpf(lam)
    T1 = mp.tanh(1)
    return mp.tanh(mp.sqrt(x)) / T1 * x ** (mp.mpf(1) / 2 * (1 - 2 * mp.tanh(x ** 2) / T1) + lam * mp.tanh(x ** 2))


def test_the_shipped_airframe_is_feasible(bounds):
    rows = airframe_checks(PRAC, bounds)
    assert [r["id"] for r in rows] == ["thrust (max)", "thrust (min)", "torque x (roll)", "torque y (pitch)",
                                       "torque z (yaw)"]
    assert all(r["held"] and r["relied_on"] for r in rows)
    yaw = rows[-1]
    # 4 rotors x c_tau_f x headroom min(26.6 - 10.64, 10.64) at hover, against sup|d3_z| = 0.15 N m on [0, 10] s
    assert yaw["lhs"] == pytest.approx(4 * 0.0244 * (4.34 * 9.81 / 4)) and yaw["rhs"] == pytest.approx(0.15, abs=1e-6)


def test_the_c_tau_f_of_ref_25_is_a_named_yaw_infeasibility(bounds):
    ro = dataclasses.replace(PRAC.vehicle.rotors, c_tau_f=8.004e-4)
    scn = dataclasses.replace(PRAC, vehicle=dataclasses.replace(PRAC.vehicle, rotors=ro))
    rows = {r["id"]: r for r in airframe_checks(scn, bounds)}
    yaw = rows["torque z (yaw)"]
    assert not yaw["held"] and yaw["lhs"] == pytest.approx(0.0341, abs=1e-4)
    assert "infeasible" in yaw["reason"] and "yaw" in yaw["reason"] and "c_tau_f" in yaw["reason"]
    assert rows["torque x (roll)"]["held"]


def test_no_rotors_no_airframe_checks(bounds):
    assert airframe_checks(S.load(), bounds) == []


@pytest.mark.parametrize("y,lam", [(1e-6, 3.0), (0.01, 3.0), (0.3, 3.0), (2.0, 3.0), (0.05, 2.5), (40.0, 5.0)])
def test_tau_inverse_upper_bounds_the_mpmath_root(y, lam):
    x = tau_inverse_upper(y, lam)
    with mp.workdps(40):
        root = mp.findroot(lambda v: _tau_mp(v, lam) - y, (mp.mpf(1e-30), mp.mpf(10)), solver="bisect")
        assert x >= root and x <= root * (1 + 1e-12)


def test_practical_bounds_from_their_formulas(bounds):
    g = practical_guarantees(PRAC, bounds, phi_positive=True)
    eps, pg = PRAC.practical.position_boundary, PRAC.position
    with mp.workdps(30):
        sm = mp.findroot(lambda x: 2 * x ** 2 * mp.log(x) + mp.tanh(x ** 2) * mp.cosh(x ** 2) ** 2, 0.58)
        mu = float(sm ** (pg.lambda_s * mp.tanh(sm ** 2)))
    for i, row in enumerate(g["axes"]):
        ds = bounds["d1_dot"][i] + bounds["d2"][i]
        assert row["s_bound"] == pytest.approx(eps * ds / (pg.K_s[i] * mu), rel=1e-12)
        # |e| bound: tau(e) = b_s/beta
        with mp.workdps(30):
            e_root = mp.findroot(lambda v: _tau_mp(v, pg.lambda_x1) - row["s_bound"] / pg.beta_m, 0.01)
        assert row["e_p_bound_beta_m"] == pytest.approx(float(e_root), rel=1e-12)
        assert row["consistent"]
    assert g["consistent"] and g["no_longer_apply"] and g["hold"]
