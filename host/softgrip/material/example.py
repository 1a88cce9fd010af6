"""The shipped example tensile test: SYNTHETIC data from a stated Yeoh law with noise (not a measurement).

A GB/T 528 type-1 dumbbell (gauge 25 mm x 5 mm x 2 mm) pulled at 5 mm/min and sampled at 1 Hz: 1 mm of
slack before it takes load, Gaussian noise on the force, and a clean break at 290 % strain after which the
machine records ten more points. Regenerate the shipped file with
    python -m softgrip.material.example host/softgrip/material/data/example_tensile.csv
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .laws import Yeoh
from .tensile import GAUGE_LENGTH, THICKNESS, WIDTH

EXAMPLE_LAW = Yeoh(c10=110e3, c20=-3.0e3, c30=200.0)   # Pa; C10 close to the paper's 0.11392 MPa
SEED = 8
NOISE_N = 0.02              # rms force noise, N
SLACK_MM = 1.0              # crosshead travel before the specimen takes load
BREAK_STRAIN = 2.9          # engineering strain at fracture
SPEED_MM_MIN = 5.0          # crosshead speed, as in the paper
RATE_HZ = 1.0               # sampling rate
AFTER_BREAK = 10            # samples recorded after the break
EXAMPLE_PATH = Path(__file__).with_name("data") / "example_tensile.csv"


def generate(seed: int = SEED, law=EXAMPLE_LAW, noise_n: float = NOISE_N, slack_mm: float = SLACK_MM,
             break_strain: float = BREAK_STRAIN):
    """Generates the example test: returns (time s, displacement mm, force N) rows from the seed; noise_n in N rms,
    slack_mm in mm, break_strain dimensionless.
    """
    rng = np.random.default_rng(seed)
    step = SPEED_MM_MIN / 60.0 / RATE_HZ
    n_load = int(np.floor((slack_mm + break_strain * GAUGE_LENGTH * 1e3) / step)) + 1
    n = n_load + AFTER_BREAK
    time = np.arange(n) / RATE_HZ
    disp = np.round(np.arange(n) * step, 4)
    strain = np.clip(disp - slack_mm, 0.0, None) / (GAUGE_LENGTH * 1e3)
    force = law.uniaxial(1.0 + strain) * WIDTH * THICKNESS
    force[n_load:] = 0.0
    force = force + rng.normal(0.0, noise_n, n)
    return time, disp, np.round(force, 4)


def header(seed: int = SEED) -> str:
    """The file's comment header: the generating law, its parameters, the noise and the specimen."""
    law = EXAMPLE_LAW
    return "\n".join([
        "# softgrip example tensile test - SYNTHETIC, generated, not measured",
        f"# generator: python -m softgrip.material.example (softgrip/material/example.py), seed {seed}",
        f"# law: yeoh, c10 = {law.c10:.1f} Pa, c20 = {law.c20:.1f} Pa, c30 = {law.c30:.1f} Pa "
        "(nominal stress P = 2 (l - l^-2) (c10 + 2 c20 (I1-3) + 3 c30 (I1-3)^2), I1 = l^2 + 2/l)",
        f"# specimen: GB/T 528 type-1 dumbbell, gauge length {GAUGE_LENGTH * 1e3:g} mm, width {WIDTH * 1e3:g} mm, "
        f"thickness {THICKNESS * 1e3:g} mm",
        f"# test: crosshead {SPEED_MM_MIN:g} mm/min, sampled at {RATE_HZ:g} Hz; slack {SLACK_MM:g} mm before the specimen "
        f"takes load; fracture at strain {BREAK_STRAIN:g}, then {AFTER_BREAK} samples of the broken specimen",
        f"# noise: gaussian on force, {NOISE_N:g} N rms; force rounded to 0.1 mN, displacement to 0.1 um",
        "time_s,displacement_mm,force_N",
    ])


def write(path: str | Path, seed: int = SEED) -> Path:
    """Writes the example CSV (time s, displacement mm, force N) to path; returns the path."""
    path = Path(path)
    time, disp, force = generate(seed)
    rows = [f"{t:.1f},{d:.4f},{f:.4f}" for t, d, f in zip(time, disp, force)]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header(seed) + "\n" + "\n".join(rows) + "\n")
    return path


if __name__ == "__main__":
    out = write(sys.argv[1] if len(sys.argv) > 1 else EXAMPLE_PATH, int(sys.argv[2]) if len(sys.argv) > 2 else SEED)
    print(f"wrote {out}")
