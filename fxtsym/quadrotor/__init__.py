"""Section III of the paper: the quadrotor and its fixed-time controller.

* :mod:`.plant`           the plant (31)-(34), unit quaternion attitude
* :mod:`.position`        the error system (42)-(43) and its law from (20); (44) as printed
* :mod:`.desired`         thrust, filter and desired attitude (37)-(41), omega_d
* :mod:`.attitude`        attitude error and law (45)-(53)
* :mod:`.differentiator`  Levant's robust exact differentiator (the paper's [22])
* :mod:`.practical`       the flight-ready variant's named deviations P1-P9
* :mod:`.fixed_time`      the fixed-time variant F1 (Theorem F)
* :mod:`.controller`      the assembled discrete-time step, its vector layout and input envelope
"""
