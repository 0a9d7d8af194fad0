import os
import shutil

import pytest


def require_tool(tool: str, package: str):
    """Skip when a tool is missing, naming the Debian package; under CI (CI=true) fail instead."""
    if shutil.which(tool) is None:
        msg = f"{tool} not found: install the Debian package {package}"
        if os.environ.get("CI"):
            pytest.fail(msg + " (CI must run this test, not skip it)")
        pytest.skip(msg)
