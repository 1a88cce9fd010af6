"""Builders of synthetic tensile-test CSVs for the material tests."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from softgrip.cli import main
from softgrip.material.example import EXAMPLE_LAW, generate


# Writes rows under a header line (and optional comment lines) as a CSV file.
def write_csv(path: Path, header: str, rows, comments: str = "") -> Path:
    text = (comments + "\n" if comments else "") + header + "\n" + "\n".join(",".join(f"{v:.6g}" for v in r) for r in rows)
    path.write_text(text + "\n")
    return path


# An example-like force/displacement file from a seed (the shipped example's settings unless overridden).
def example_csv(path: Path, seed: int = 8, **kw) -> Path:
    t, d, f = generate(seed, **kw)
    return write_csv(path, "time_s,displacement_mm,force_N", zip(t, d, f))


# Clean displacement (mm) and force (N) of the example law without slack or noise, up to a strain.
def clean_curve(n: int = 200, strain_max: float = 2.0, law=EXAMPLE_LAW):
    strain = np.linspace(0.0, strain_max, n)
    return strain * 25.0, law.uniaxial(1 + strain) * 10e-6


# Runs the CLI; returns (exit code, stdout, stderr).
def run(capsys, *argv):
    code = main(["material", "fit", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


# Runs the CLI with --json and returns the parsed report.
def run_json(capsys, *argv) -> dict:
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)
