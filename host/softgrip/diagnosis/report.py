"""The report folder: report.md, diagnosis.json and PNG plots (measured vs simulated before/after,
residual by regime, candidate ranking)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import SoftgripError


def write_report(d, folder) -> Path:
    """Writes DIR/report.md, DIR/diagnosis.json and the plots; returns the markdown path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SoftgripError(f"cannot create {folder}: {exc.strerror}") from None
    ds = d.dataset
    (folder / "diagnosis.json").write_text(json.dumps(d.to_dict(), indent=2) + "\n")
    k = next(i for i, e in enumerate(ds.entries) if e.hold.any())
    e = ds.entries[k]
    ch = int(np.flatnonzero(ds.active)[0])
    before = ds.compare(k, [], phase=d.baseline.phases[k])
    after = ds.compare(k, d.chosen.model, phase=d.chosen.phases[k]) if d.chosen else None
    t = e.log.time[before["rows"]]
    sigs = [s for s in ("pressure", "angle") if s in before]
    fig, axes = plt.subplots(len(sigs) + 1, 1, figsize=(10, 3 + 2.5 * len(sigs)), sharex=True)
    for ax, s in zip(axes, sigs):
        sc, unit = (1e-3, "kPa") if s == "pressure" else (180 / np.pi, "deg")
        ax.plot(t, before[s][0][:, ch] * sc, "k", lw=1.2, label="measured")
        ax.plot(t, before[s][1][:, ch] * sc, "C0", lw=1, label="nominal model")
        if after:
            ax.plot(t, after[s][1][:, ch] * sc, "C3--", lw=1, label=" + ".join(d.effects))
        ax.set_ylabel(f"ch{ch + 1} {s} ({unit})")
        ax.legend(loc="upper right", fontsize=8)
    ax = axes[-1]
    ax.plot(t, (before["pressure"][0][:, ch] - before["pressure"][1][:, ch]) / 1e3, "C0", lw=0.8, label="nominal")
    if after:
        ax.plot(t, (after["pressure"][0][:, ch] - after["pressure"][1][:, ch]) / 1e3, "C3", lw=0.8,
                label="with " + " + ".join(d.effects))
    fl = ds.floor["pressure"] / 1e3
    ax.axhspan(-fl, fl, color="0.85", label="noise floor")
    ax.set_ylabel("residual (kPa)")
    ax.set_xlabel(f"time in {e.log.name} (s, held-out rows scored)")
    ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{d.verdict} ({d.confidence})" + (f": {' + '.join(d.effects)}" if d.effects else ""))
    fig.tight_layout()
    fig.savefig(folder / "measured_vs_simulated.png", dpi=110)
    plt.close(fig)

    key = f"pressure ch{ch + 1}"
    regs = ["inflating", "holding", "venting", "rest"]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for j, (label, w) in enumerate((("nominal", d.where_before), ("after", d.where_after))):
        if not w or key not in w["signals"]:
            continue
        vals = [w["signals"][key]["regimes"].get(r, {}).get("rms", 0.0) for r in regs]
        ax.bar(np.arange(4) + 0.38 * j, vals, 0.38, label=label)
    ax.axhline(ds.floor["pressure"] / 1e3, color="k", ls=":", label="floor")
    ax.set_xticks(np.arange(4) + 0.19, regs)
    ax.set_ylabel(f"{key} residual RMS (kPa)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "residual_by_regime.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 0.4 * len(d.ranking) + 1.5))
    names = [f.names[0] for f in d.ranking][::-1]
    vals = [f.hold_rms for f in d.ranking][::-1]
    ax.barh(names, vals, color="C0")
    ax.axvline(d.baseline.hold_rms, color="k", label="nominal model")
    ax.axvline(1.0, color="0.5", ls=":", label="noise floor")
    ax.set_xlabel("held-out residual RMS (noise-floor units)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "ranking.png", dpi=110)
    plt.close(fig)

    md = [f"# softgrip diagnose\n", "```", d.summary, "```\n",
          "![measured vs simulated](measured_vs_simulated.png)\n",
          "## Where the residual lies (nominal model)\n",
          "| signal | RMS | bias | floor | share | lag (ms) | transient share | points to |",
          "|---|---|---|---|---|---|---|---|"]
    ptr = {p["signal"]: p["subsystem"] for p in d.where_before["pointer"]}
    for key2, s in d.where_before["signals"].items():
        md.append(f"| {key2} | {s['rms']:.3g} {s['unit']} | {s['bias']:.3g} | {s['floor']:.3g} | {s['share']:.0%} | "
                  f"{s['lag_s'] * 1e3:.0f} | {s['transient_share']:.0%} | {ptr.get(key2, 'at the floor')} |")
    md += ["\n![residual by regime](residual_by_regime.png)\n", "## Candidate ranking\n",
           "![ranking](ranking.png)\n", "Full figures: diagnosis.json (schema in docs/diagnosis.md).\n"]
    path = folder / "report.md"
    path.write_text("\n".join(md) + "\n")
    return path
