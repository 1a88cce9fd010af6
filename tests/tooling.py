"""Helpers for tests that need real tools (avr-gcc, simavr, git): import with `from tooling import require_tool`."""
from __future__ import annotations

import os
import shutil

import pytest
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


# Returns the path of a tool; in CI a missing tool fails the test, elsewhere it skips with what to install.
def require_tool(name: str, package: str) -> str:
    path = shutil.which(name)
    if path:
        return path
    message = f"{name} not found: install the Debian package {package} (or run ./scripts/test)"
    if os.environ.get("CI"):
        pytest.fail(message)
    pytest.skip(message)
