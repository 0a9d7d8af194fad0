"""Controllers to compare the paper's against, and the registry of every controller variant.

A *controller module* provides the protocol the code generator and the simulator use:
``layout_for(scenario)``, ``variant_of(scenario)``, ``build_step(scenario, precision, law=None)``,
``build_reset(scenario, precision)``, ``build_mix(scenario, precision)``, ``default_params(scenario)``,
``params_vector(scenario)``, ``UNITS`` and ``ENVELOPE``, and optionally ``PARAM_RULES`` (rules on its own
parameters, added to those of :mod:`fxtsym.quadrotor.rules`; :func:`param_rules`).  :func:`controller_for` picks the module
of a scenario's ``[controller] variant``:

* ``"paper"``, ``"practical"``, ``"fixed_time"``: :mod:`fxtsym.quadrotor.controller` (the paper's law, its
  flight-ready variant, and the fixed-time variant F1 of :mod:`fxtsym.quadrotor.fixed_time`);
* ``"geometric"``: :mod:`.geometric`, Lee, Leok and McClamroch's SE(3) tracking controller (the paper's [25]);
* further variants (baselines) are registered in :data:`BASELINES`.
"""
from __future__ import annotations

import importlib

from ..quadrotor import controller as _quadrotor_controller

__all__ = ["BASELINES", "VARIANTS", "controller_module", "controller_for", "param_rules"]

#: baseline variant -> module (relative to this package) implementing the controller protocol
BASELINES: dict[str, str] = {"geometric": ".geometric"}

#: every variant a scenario can choose
VARIANTS = tuple(_quadrotor_controller.VARIANTS) + tuple(BASELINES)


def controller_module(variant: str):
    """The controller module of a variant (ValueError naming the known ones for an unknown variant)."""
    if variant in _quadrotor_controller.VARIANTS:
        return _quadrotor_controller
    if variant in BASELINES:
        return importlib.import_module(BASELINES[variant], __name__)
    raise ValueError(f"variant={variant!r}: must be one of {VARIANTS}")


def controller_for(scenario):
    """The controller module of a scenario (the paper's when the scenario has no [controller] section)."""
    ctl = getattr(scenario, "controller", None)
    return controller_module(getattr(ctl, "variant", "paper") if ctl is not None else "paper")


def param_rules(module, scenario) -> list:
    """The parameter rules (:mod:`fxtsym.quadrotor.rules`) of a controller module on a scenario's layout: the
    shared rules whose members the layout has, then the module's own ``PARAM_RULES``."""
    from ..quadrotor import rules
    lay = module.layout_for(scenario) if hasattr(module, "layout_for") else module.LAYOUT
    return rules.for_layout(lay["params"], getattr(module, "PARAM_RULES", ()))
