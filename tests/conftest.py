"""Shared test helpers.  ``tests/`` is put on sys.path so that every test folder can import the
independent references (``reference.py``: 50-digit mpmath from the printed formulas;
``symcheck.py``: zero tests of large SymPy residuals) and :func:`require_tool`."""
import os
import shutil
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))


def require_tool(tool: str, package: str):
    """Skip when a tool is missing, naming the Debian package; under CI (CI=true) fail instead."""
    if shutil.which(tool) is None:
        msg = f"{tool} not found: install the Debian package {package}"
        if os.environ.get("CI"):
            pytest.fail(msg + " (CI must run this test, not skip it)")
        pytest.skip(msg)


def require_module(module: str, install: str):
    """Skip when a Python package is missing, naming how to install it; under CI (CI=true) fail instead."""
    import importlib.util
    if importlib.util.find_spec(module) is None:
        msg = f"Python package {module} not installed: {install}"
        if os.environ.get("CI"):
            pytest.fail(msg + " (CI must run this test, not skip it)")
        pytest.skip(msg)


def require_campaign_extra():
    """The packages of the ``campaign`` extra (dask[distributed], pyarrow, tqdm)."""
    for mod, req in (("distributed", "dask[distributed]"), ("pyarrow", "pyarrow"), ("tqdm", "tqdm")):
        require_module(mod, f"{req} (the campaign extra: pip install -e '.[campaign]'; make test installs it)")
