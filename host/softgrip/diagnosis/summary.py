"""The terminal summary of a Diagnosis."""
from __future__ import annotations

import numpy as np

from .verdict import MIN_SHRINK, transfer_fails


def _fmt_params(f, ds) -> str:
    parts = []
    for cand, vals in f.model:
        for p in cand.params:
            v = vals[p.name]
            if p.scope == "global":
                parts.append(f"{cand.name}.{p.name} = {float(v):.4g} {p.unit}")
            else:
                vs = ", ".join(f"ch{c + 1} {float(v[c]):.4g}" for c in np.flatnonzero(ds.active))
                parts.append(f"{cand.name}.{p.name} = [{vs}] {p.unit}")
    return "\n    ".join(parts)


def summary(d) -> str:
    """Multi-line human summary: verdict, gap against the floor, ranking, where, the chosen fit."""
    ds = d.dataset
    lines = [f"verdict: {d.verdict} (confidence {d.confidence})"
             + (f" -> {' + '.join(d.effects)}" if d.effects else "")]
    lines.append(f"data: {ds.split}; signals: {', '.join(s for s, ok in ds.has.items() if ok)}; "
                 f"active channels: {', '.join(str(c + 1) for c in np.flatnonzero(ds.active))}")
    lines.append(f"noise floor: pressure {ds.floor['pressure']:.0f} Pa, angle {np.degrees(ds.floor['angle']):.2f} deg "
                 f"(period-averaged)")
    lines.append(f"nominal model: held-out residual {d.baseline.hold_rms:.2f} x floor (fit {d.baseline.fit_rms:.2f})")
    for w in d.where_before["pointer"]:
        lines.append(f"  where: {w['signal']}: points to {w['subsystem']} ({'; '.join(w['why'])})")
    if d.chosen:
        sig, shrink, p = d.chosen.vs_base
        lines.append(f"chosen: {' + '.join(d.chosen.names)}: held-out {d.chosen.hold_rms:.2f} x floor, "
                     f"shrink {shrink:.0%} (signed-rank test p = {p:.2g})")
        lines.append("    " + _fmt_params(d.chosen, ds))
        if d.transfer is not None:
            lines.append(f"  transfer: refitted on the held-out data the residual would be {d.transfer:.2f}x smaller"
                         + (" -- the held-out data want other parameters (a drift, or an effect outside the "
                            "library): confidence low" if transfer_fails(d.transfer, d.chosen.hold_rms) else ""))
    if d.verdict == "unexplained" and d.ranking:
        best = d.ranking[0]
        sig, shrink, p = best.vs_base
        if shrink >= MIN_SHRINK:
            lines.append(f"  note: {best.names[0]} shrinks the held-out residual by {shrink:.0%}, but over "
                         f"{len(best.hold_blocks)} held-out blocks of {ds.block:g} s the signed-rank test gives "
                         f"p = {p:.2g} (needs < 0.05)")
    for note in d.notes:
        lines.append(f"  note: {note}")
    lines.append("ranking (single effects, held-out residual x floor, shrink):")
    for f in d.ranking[:8]:
        sig, shrink, p = f.vs_base
        lines.append(f"  {f.names[0]:<20} {f.hold_rms:7.2f}  {shrink:6.0%}{'  *' if sig else ''}")
    for f in d.pairs[:3]:
        lines.append(f"  pair {' + '.join(f.names):<34} {f.hold_rms:7.2f}")
    for name, why in d.skipped.items():
        lines.append(f"  {name:<20} not tried: {why}")
    lines.append(f"({d.seconds:.1f} s)")
    return "\n".join(lines)
