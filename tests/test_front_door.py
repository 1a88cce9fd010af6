"""The README's two commands, from a fresh clone of the committed tree (the toolchain already installed)."""
import os
import re
import subprocess
from pathlib import Path

import pytest

from tooling import require_tool

ROOT = Path(__file__).resolve().parent.parent


def test_readme_names_exactly_the_two_scripts():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Two commands.*?```sh\n(.*?)```", readme, re.S).group(1)
    commands = [ln.split("#")[0].strip() for ln in block.splitlines() if ln.strip()]
    assert commands == ["./scripts/demo", "./scripts/test"]
    assert "./scripts/test" in (ROOT / ".ci" / "run").read_text()


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    require_tool("git", "git")
    require_tool("avr-gcc", "gcc-avr")
    require_tool("simavr", "simavr")
    dest = tmp_path_factory.mktemp("fresh") / "softgrip"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(dest)], check=True)
    return dest


def _run(args, cwd, timeout):
    env = {k: v for k, v in os.environ.items() if not k.startswith("VIRTUAL_ENV")}
    env["PATH"] = ":".join(p for p in env.get("PATH", "").split(":") if ".venv" not in p)
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def test_demo_command_from_a_fresh_clone(clone):
    proc = _run(["./scripts/demo", "--quick", "--out", "build/demo"], clone, timeout=400)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    out = clone / "build" / "demo"
    for name in ("bending_test.csv", "grasp_test.csv", "bending_tracking.png", "bending_angle.png",
                 "grasp_capacity.png", "summary.txt"):
        assert (out / name).exists(), name
    assert "HOLDS" in proc.stdout and "lost on the link: 0" in proc.stdout
    assert "bending_angle.png" in proc.stdout                       # the demo prints where the plots are


def test_test_command_from_a_fresh_clone(clone):
    # The same script with a small selection, so the suite does not run itself recursively.
    proc = _run(["./scripts/test", "tests/host/test_protocol.py", "tests/firmware/test_firmware_avr.py"], clone,
                timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert re.search(r"\d+ passed", proc.stdout)
