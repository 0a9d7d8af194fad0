"""High-precision (mpmath, 50 digits) references written straight from the paper's formulas.

tau is the reconstructed (5) in its printed shape; phi is (11) exactly as printed, with its
removable singularity at 0 given by the limit 1/tanh(1).  Nothing here imports fxtsym.
"""
import mpmath as mp

DPS = 50


def tau_ref(x, lam):
    with mp.workdps(DPS):
        x = mp.mpf(x); lam = mp.mpf(lam)
        if x == 0:
            return mp.mpf(0)
        a = abs(x); t1 = mp.tanh(1); th = mp.tanh(x**2)
        e = mp.mpf(1) / 2 * (1 - 2 * th / t1) + lam * th
        return mp.sign(x) * mp.tanh(mp.sqrt(a)) / t1 * a**e


def phi_ref(x, lam):
    with mp.workdps(DPS):
        x = mp.mpf(x); lam = mp.mpf(lam); t1 = mp.tanh(1)
        if x == 0:
            return 1 / t1
        a = abs(x); tau = tau_ref(x, lam)
        c = (lam * t1 - 1) / t1
        y = x**2
        term1 = tau / (2 * x)
        term2 = a ** (c * mp.tanh(y)) / (2 * t1 * mp.cosh(mp.sqrt(a)) ** 2)
        # (11) as printed: tau (lam tanh1 - 1){2x^2 ln|x| + tanh(x^2) cosh^2(x^2)} / (x tanh1 cosh^2(x^2))
        term3 = tau * (lam * t1 - 1) * (2 * y * mp.log(a) + mp.tanh(y) * mp.cosh(y) ** 2) / (x * t1 * mp.cosh(y) ** 2)
        return term1 + term2 + term3


def h_ref(s, lam):
    with mp.workdps(DPS):
        s = mp.mpf(s); lam = mp.mpf(lam)
        if s == 0:
            return mp.mpf(1)
        return abs(s) ** (lam * mp.tanh(s**2))
