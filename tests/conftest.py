"""Shared pytest options: --port for opt-in hardware tests, and tool requirements that are an error in CI."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "host"))


def pytest_addoption(parser):
    parser.addoption("--port", default=None, help="serial port of a real softgrip board, e.g. /dev/ttyACM0")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--port"):
        return
    skip = pytest.mark.skip(reason="hardware test: pass --port /dev/ttyACM0 to run it on a real board")
    for item in items:
        if "hardware" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def hardware_port(request):
    return request.config.getoption("--port")
