"""Design: the practical variant's gains and limits chosen from the airframe, each by a stated rule.

* :mod:`.bandwidth`  the loop bandwidths the airframe allows (thrust margin, torque authority, motor lag,
  control rate), :func:`bandwidths`
"""
from .bandwidth import Bandwidths, bandwidths

__all__ = ["Bandwidths", "bandwidths"]
