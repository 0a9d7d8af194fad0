"""Campaign specs: a label of ``variants`` that flies a registered variant with its own section
(``[variant_of]``): the label is the rows' variant, the scenario it writes has the registered variant and the
labelled section, and a wrong label is refused with its key."""
from __future__ import annotations

import tomllib

import pytest

from fxtsym.campaigns.spec import SpecError, load_spec
from fxtsym.campaigns.variants import variant_toml

SPEC = """
name = "labels"
scenario = "paper_vehicle_practical"
variants = ["geometric", "geometric_flown", "cascaded"]
seed = 1
[variant_sections]
geometric = "paper_vehicle_geometric"
geometric_flown = "paper_vehicle_geometric_flown"
cascaded = "paper_vehicle_cascaded"
[variant_of]
geometric_flown = "geometric"
[[group]]
name = "g"
position_error = 0.1
"""


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_a_label_flies_its_variant_with_its_section(tmp_path):
    spec = load_spec(_write(tmp_path, SPEC))
    assert spec.variant("geometric_flown") == "geometric" and spec.variant("cascaded") == "cascaded"
    flown = tomllib.loads(variant_toml(spec, "geometric_flown"))
    plain = tomllib.loads(variant_toml(spec, "geometric"))
    assert flown["controller"]["variant"] == plain["controller"]["variant"] == "geometric"
    assert flown["geometric"]["form"] == "flown" and "form" not in plain["geometric"]
    assert tomllib.loads(variant_toml(spec, "cascaded"))["controller"]["variant"] == "cascaded"
    assert spec.as_dict()["variant_of"] == {"geometric_flown": "geometric"}


@pytest.mark.parametrize("old,new,key", [
    ('geometric_flown = "geometric"\n[[group]]', 'geometric_flown = "nope"\n[[group]]', "variant_of.geometric_flown"),
    ('[variant_of]\n', '[variant_of]\ncascaded = "geometric"\n', "variant_of.cascaded"),
    ('[variant_of]\n', '[variant_of]\nextra = "geometric"\n', "variant_of.extra"),
    ('[variant_of]\ngeometric_flown = "geometric"\n', '', "variants[1]"),
])
def test_a_wrong_label_is_refused_with_its_key(tmp_path, old, new, key):
    with pytest.raises(SpecError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_spec(_write(tmp_path, SPEC.replace(old, new)))
