"""The package namespace is the API (as in python-control): every public name resolves, is documented, and
documents each of its parameters in a numpydoc ``Parameters`` section.

The docstrings are parsed with docstring_parser (numpydoc style), not by fxtsym's own code.  A public
function or class added to ``fxtsym.__all__`` without a docstring, or a parameter added without a line in
it, fails here; so does an undocumented public method of a public class.
"""
import inspect
import pydoc

import docstring_parser
import pytest

import fxtsym

PUBLIC = [n for n in fxtsym.__all__ if n != "__version__"]
SKIP_PARAMS = {"self", "cls"}


def _documented_params(obj) -> set:
    doc = docstring_parser.parse(inspect.getdoc(obj) or "", style=docstring_parser.DocstringStyle.NUMPYDOC)
    names = set()
    for p in doc.params:
        names.update(n.strip() for n in p.arg_name.split(","))
    return names


def _signature_params(obj) -> list:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values()
            if p.name not in SKIP_PARAMS and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def _public_methods(cls):
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(member, (staticmethod, classmethod)):
            member = member.__func__
        if inspect.isfunction(member):
            yield name, member


@pytest.mark.parametrize("name", PUBLIC)
def test_every_public_name_resolves_and_has_a_docstring(name):
    obj = getattr(fxtsym, name)
    assert (inspect.getdoc(obj) or "").strip(), f"fxtsym.{name} has no docstring"


@pytest.mark.parametrize("name", [n for n in PUBLIC if inspect.isfunction(getattr(fxtsym, n))])
def test_every_parameter_of_a_public_function_is_documented(name):
    fn = getattr(fxtsym, name)
    missing = [p for p in _signature_params(fn) if p not in _documented_params(fn)]
    assert not missing, f"fxtsym.{name}: parameters without a line in its Parameters section: {missing}"
    doc = docstring_parser.parse(inspect.getdoc(fn), style=docstring_parser.DocstringStyle.NUMPYDOC)
    assert doc.returns is not None, f"fxtsym.{name} documents no Returns section"


@pytest.mark.parametrize("name", [n for n in PUBLIC if inspect.isclass(getattr(fxtsym, n))])
def test_public_methods_of_public_classes_are_documented(name):
    cls = getattr(fxtsym, name)
    for meth_name, meth in _public_methods(cls):
        assert (inspect.getdoc(meth) or "").strip(), f"fxtsym.{name}.{meth_name} has no docstring"
        params = _signature_params(meth)
        if params:
            missing = [p for p in params if p not in _documented_params(meth)]
            assert not missing, f"fxtsym.{name}.{meth_name}: parameters not documented: {missing}"


def test_help_lists_the_calls():
    text = pydoc.render_doc(fxtsym, renderer=pydoc.plaintext)
    for name in ("load_scenario", "generate", "verify", "simulate", "campaign", "load"):
        assert f"{name}(" in text, f"help(fxtsym) does not list {name}"
    for name in ("Scenario", "Flight", "FlightMetrics", "Generated"):
        assert name in text
