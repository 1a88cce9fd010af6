"""PNG plots of a log: pressure and setpoint per channel, duty, faults, bending angle when logged."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .client import INFORMATIONAL_FAULTS  # noqa: E402
from .logs import Log  # noqa: E402


def plot_log(log: Log, out: str | Path, title: str | None = None) -> Path:
    """Draws the log overview (pressure in kPa, duty in %, faults, angle when logged) and writes it to `out` (PNG);
    returns the path.
    """
    n = log.channels
    has_angle = log.angle is not None and np.isfinite(log.angle).any()
    rows = 3 + (1 if has_angle else 0)
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(10, 2.4 * rows + 0.6),
                             gridspec_kw={"height_ratios": [3, 1.6, 0.9] + ([2] if has_angle else [])})
    ax_p, ax_d, ax_f = axes[:3]
    t = log.time - (log.time[0] if len(log.time) else 0.0)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(n):
        c = colors[i % len(colors)]
        ax_p.plot(t, log.pressure[:, i] / 1e3, color=c, lw=1.0, label=f"ch{i + 1}")
        if np.isfinite(log.setpoint[:, i]).any():
            ax_p.plot(t, log.setpoint[:, i] / 1e3, "--", color=c, lw=0.8)
        ax_d.plot(t, log.duty[:, i] * 100, color=c, lw=0.6)
        ax_f.step(t, (log.channel_faults[:, i] > 0) * (i + 1), where="post", color=c, lw=0.8)
    if np.isfinite(log.supply).any() and np.nanmax(log.supply) > 0:
        ax_p.plot(t, log.supply / 1e3, ":", color="0.4", lw=0.8, label="supply")
    latching = (log.faults.astype(np.int64) & ~INFORMATIONAL_FAULTS) > 0
    ax_f.step(t, latching * (n + 1), where="post", color="k", lw=1.0)
    lost = np.flatnonzero(log.gap > 0)
    for k in lost:
        ax_p.axvline(t[k], color="red", lw=0.5, alpha=0.6)
    ax_p.set_ylabel("pressure [kPa]\n(dashed: setpoint)")
    ax_p.legend(loc="upper right", ncol=min(n + 1, 5), fontsize=8)
    ax_p.grid(alpha=0.3)
    ax_d.set_ylabel("valve duty [%]")
    ax_d.set_ylim(-3, 103)
    ax_d.grid(alpha=0.3)
    ax_f.set_ylabel("faults")
    ax_f.set_yticks(range(n + 2), ["none"] + [f"ch{i + 1}" for i in range(n)] + ["global"], fontsize=7)
    if has_angle:
        ax_a = axes[3]
        for i in range(n):
            ax_a.plot(t, np.rad2deg(log.angle[:, i]), color=colors[i % len(colors)], lw=1.0)
        ax_a.set_ylabel("bending angle [deg]")
        ax_a.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    name = title or Path(log.path).name
    lost_txt = f", {int(log.gap.sum())} frames lost (red lines)" if len(lost) else ", no frames lost"
    fig.suptitle(f"{name}: {len(log)} frames{lost_txt}", fontsize=10)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
