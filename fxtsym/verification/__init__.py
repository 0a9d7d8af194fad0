"""Verification: every printed equation and constant of the paper is a claim to check.

* :mod:`.checker`      the phi certificate format and its independent checker (stdlib + flint only)
* :mod:`.certificate`  arb proofs that phi_lambda > 0 (Lemma 2.3 b)), the positivity window of lambda
* :mod:`.conditions`   the conditions (2)-(25) of Lemmas 2.1-2.2 and Theorem 2.1, s_m and mu
* :mod:`.bounds`       rigorous upper bounds of sup |d(t)| of scenario signals
* :mod:`.gains`        the conditions and settling-time bounds for a scenario, axis by axis
* :mod:`.audit`        the machine-checked audit of (1)-(53) and the constants
* :mod:`.settling_certificate`  Theorem F of the fixed-time variant proved for a scenario (T_max, arb)
* :mod:`.settling_checker`      its independent checker (stdlib + flint + :mod:`.checker` only)
* :mod:`.fixed_time_region`     where T_max can hold on a vehicle with rotors (from the actuator limits)
* :mod:`.report`       ``fxtsym verify``: all of the above into report.md / report.json
"""
