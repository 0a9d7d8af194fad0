"""Design: the practical variant's gains and limits chosen from the airframe, each by a stated rule.

* :mod:`.bandwidth`  the loop bandwidths the airframe allows (thrust margin, torque authority, motor lag,
  control rate), :func:`bandwidths`
* :mod:`.requirements`  what a design must achieve (:class:`Requirements`) and the refusal (:class:`DesignError`)
* :mod:`.rules`  the rule of each gain and limit
* :mod:`.design`  :func:`design`: a complete scenario, the rules beside its values, the paper's conditions checked
"""
from .bandwidth import Bandwidths, bandwidths
from .design import Design, design
from .requirements import DesignError, Requirements

__all__ = ["Bandwidths", "bandwidths", "Design", "design", "DesignError", "Requirements"]
