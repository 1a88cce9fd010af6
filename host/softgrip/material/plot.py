"""The fit as a picture (PNG, matplotlib Agg): raw record with its trims, the small-strain slope, every
model against the data with the 5 % band, and each model's deviation from the data."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import SoftgripError  # noqa: E402
from .analysis import Analysis  # noqa: E402
from .fitting import BAND  # noqa: E402

COLORS = {"neo-hookean": "tab:blue", "mooney-rivlin": "tab:orange", "yeoh": "tab:green",
          "ogden-1": "tab:purple", "ogden-2": "tab:red"}


def plot(a: Analysis, path: str | Path) -> Path:
    """Draws the four panels of an analysis and writes the PNG; returns its path."""
    path = Path(path)
    fig, axes = plt.subplots(2, 2, figsize=(13, 9), gridspec_kw={"width_ratios": [1, 1.6]})
    _raw(a, axes[0, 0])
    _small(a, axes[1, 0])
    _curves(a, axes[0, 1])
    _deviation(a, axes[1, 1])
    fig.suptitle(f"{Path(a.data.path).name}: recommended {a.chosen.key}", fontsize=13)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise SoftgripError(f"cannot write {path}: {exc}") from None
    finally:
        plt.close(fig)
    return path


# Panel: the record as read (strain/stress of the file's origin), kept and trimmed points.
def _raw(a: Analysis, ax):
    d, t = a.data, a.trimmed
    fd = d.source == "force-displacement"
    x = d.displacement() * 1e3 if fd else d.strain * 100
    y = d.force() if fd else d.stress / 1e6
    kept = np.zeros(len(x), bool)
    kept[t.keep] = True
    ax.plot(x[kept], y[kept], ".", ms=2, color="0.3", label=f"fitted ({kept.sum()} points)")
    cut = ~kept
    if cut.any():
        ax.plot(x[cut], y[cut], "x", ms=4, color="tab:red", label=f"trimmed ({cut.sum()} points)")
    zero = t.zero_strain * (d.gauge_length * 1e3 if fd else 100)
    ax.axvspan(x.min(), zero, color="tab:red", alpha=0.08)
    ax.axvline(zero, color="tab:red", lw=0.8, ls="--", label="zero strain (toe compensation)")
    if t.fracture:
        ax.axvspan(x[t.keep[-1]], x.max(), color="tab:red", alpha=0.08)
        ax.annotate("fracture", (x[t.keep[-1]], y[t.keep[-1]]), textcoords="offset points", xytext=(-60, 5),
                    color="tab:red")
    ax.set_xlabel("crosshead displacement [mm]" if fd else "strain as read [%]")
    ax.set_ylabel("force [N]" if fd else "stress [MPa]")
    ax.set_title("record as read: trimmed slack and fracture shaded")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)


# Panel: the first 20 % of strain with the small-strain tangent E and the chain's Neo-Hookean.
def _small(a: Analysis, ax):
    t, s = a.trimmed, a.small
    sel = t.strain <= 2 * s.strain_range[1]
    ax.plot(t.strain[sel] * 100, t.stress[sel] / 1e6, ".", ms=3, color="0.3", label="data")
    e = np.linspace(0, 2 * s.strain_range[1], 50)
    ax.plot(e * 100, s.youngs * e / 1e6, "--", color="k", lw=1, label=f"E = {s.youngs / 1e6:.4g} MPa (tangent)")
    ax.plot(e * 100, s.law().uniaxial(1 + e) / 1e6, "-", color="tab:cyan", lw=1.2,
            label=f"paper chain Neo-Hookean, C10 = {s.c10 / 1e6:.4g} MPa")
    ax.axvspan(0, s.strain_range[1] * 100, color="tab:blue", alpha=0.07, label="range E is taken over")
    ax.set_xlabel("engineering strain [%]")
    ax.set_ylabel("nominal stress [MPa]")
    ax.set_title("small strain: E -> G = E/(2(1+0.48)) -> C10 = G/2")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)


# Panel: all fits against the data, the 5 % band around the smoothed data.
def _curves(a: Analysis, ax):
    t, ref = a.trimmed, a.reference
    e = t.strain * 100
    ax.fill_between(e, ref.smooth * (1 - BAND) / 1e6, ref.smooth * (1 + BAND) / 1e6, color="0.85", label="data ± 5 %")
    ax.plot(e, t.stress / 1e6, ".", ms=2, color="0.35", label="data")
    for f in a.fits:
        chosen = f is a.chosen
        ax.plot(e, f.stress(t.strain) / 1e6, color=COLORS[f.key], lw=2.4 if chosen else 1.2,
                ls="-" if f.valid else ":", label=f"{f.key}{' (recommended)' if chosen else ''}"
                f"{'' if f.valid else ' (rejected)'}, rms {100 * f.rms_relative:.2g} %")
    ax.plot(e, a.small.law().uniaxial(1 + t.strain) / 1e6, "--", color="tab:cyan", lw=1, label="paper chain Neo-Hookean")
    ax.set_xlabel("engineering strain [%]")
    ax.set_ylabel("nominal stress [MPa]")
    ax.set_title("hyperelastic fits to the whole curve")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)


# Panel: each model's deviation from the smoothed data, the 5 % band, and where noise hides 5 %.
def _deviation(a: Analysis, ax):
    t, ref = a.trimmed, a.reference
    e = t.strain * 100
    res = ref.resolvable
    for f in a.fits:
        dev = (f.stress(t.strain) - ref.smooth) / np.where(res, ref.smooth, np.nan) * 100
        ax.plot(e, dev, color=COLORS[f.key], lw=2.4 if f is a.chosen else 1.0, ls="-" if f.valid else ":", label=f.key)
    ax.axhspan(-100 * BAND, 100 * BAND, color="tab:green", alpha=0.08)
    ax.axhline(100 * BAND, color="tab:green", lw=0.8)
    ax.axhline(-100 * BAND, color="tab:green", lw=0.8)
    if np.isfinite(ref.resolvable_from):
        ax.axvspan(0, ref.resolvable_from * 100, color="0.8", alpha=0.5, label="noise > 5 % of the data")
    ax.set_ylim(-25, 25)
    ax.set_xlabel("engineering strain [%]")
    ax.set_ylabel("(model - smoothed data) / data [%]")
    ax.set_title("deviation from the data (band: ± 5 %)")
    ax.legend(fontsize=8, ncol=3, loc="lower left")
    ax.grid(alpha=0.3)
