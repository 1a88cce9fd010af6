"""The analysis as text for a person and as JSON (SI units) for a program."""
from __future__ import annotations

import math

from .analysis import Analysis
from .fitting import BAND, MODELS, Fit
from .laws import law_to_dict

Z95 = 1.959963984540054   # two-sided 95 % normal quantile: reported intervals are +- Z95 standard errors


# A parameter in readable units: moduli in MPa, exponents bare.
def _value(v: float, err: float, unit: str) -> str:
    if unit == "Pa":
        return f"{v / 1e6:.5g} ± {Z95 * err / 1e6:.2g} MPa"
    return f"{v:.4g} ± {Z95 * err:.2g}"


# Percent text.
def _pct(x: float | None) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.3g} %"


def to_json(a: Analysis) -> dict:
    """The analysis as a JSON-ready dict (SI units)."""
    d, t, s = a.data, a.trimmed, a.small
    out = {
        "file": d.path,
        "source": d.source,
        "columns": d.columns,
        "ignored_columns": d.ignored,
        "specimen": {"gauge_length_m": d.gauge_length, "width_m": d.width, "thickness_m": d.thickness,
                     "area_m2": d.area} if d.source == "force-displacement" else None,
        "points": {"total": int(len(d.strain)), "fitted": int(len(t.strain)),
                   "slack_trimmed": t.slack["points"] if t.slack else 0,
                   "fracture_trimmed": t.fracture["points"] if t.fracture else 0},
        "slack": t.slack,
        "fracture": t.fracture,
        "end": t.end_note,
        "zero_strain_in_file": t.zero_strain,
        "noise": {"stress_Pa": t.noise, "force_N": t.noise * d.area if d.source == "force-displacement" else None},
        "peak_stress_Pa": t.peak,
        "small_strain": {
            "method": "initial tangent of a least-squares quadratic over the strain range, where it crosses zero stress",
            "youngs_Pa": s.youngs, "youngs_stderr_Pa": s.youngs_stderr, "youngs_ci95_Pa": Z95 * s.youngs_stderr,
            "strain_range": list(s.strain_range), "points": s.points, "poisson": s.poisson,
            "shear_Pa": s.shear, "c10_Pa": s.c10, "d1": s.d1,
            "law": law_to_dict(s.law()),
            "neo_hookean_vs_data": {f"{k:g}": v for k, v in a.chain_error.items()},
        },
        "uncertainty": "stderr: one standard error from the Jacobian covariance s^2 (J^T J)^-1; ci95 = 1.96 stderr",
        "band": BAND,
        "resolvable_from_strain": a.reference.resolvable_from,
        "fits": [_fit_json(f, d.gauge_length) for f in a.fits],
        "recommended": {"fit": a.chosen.key, "law": law_to_dict(a.chosen.law), "reason": a.reason},
    }
    return out


# One fit as a JSON-ready dict.
def _fit_json(f: Fit, gauge_length: float) -> dict:
    return {
        "fit": f.key, "model": f.law.name, "form": MODELS[f.key].terms,
        "parameters": {n: {"value": float(v), "stderr": float(e), "ci95": Z95 * float(e), "unit": u}
                       for n, v, e, u in zip(f.names, f.values, f.stderr, f.units)},
        "law": law_to_dict(f.law),
        "shear_modulus_Pa": f.law.shear_modulus,
        "zero_shift": {"strain": f.shift, "stderr": f.shift_stderr, "displacement_m": f.shift * gauge_length},
        "rms_Pa": f.rms, "rms_relative": f.rms_relative, "max_deviation": f.max_deviation,
        "aic": f.aic, "bic": f.bic,
        "within_5pct": f.within,
        "stable": f.stable, "stability": f.stability_note,
        "significant": f.significant, "significance": f.significance_note,
        "valid": f.valid, "problems": f.problems,
    }


def to_text(a: Analysis) -> str:
    """The analysis as the text report printed by `softgrip material fit` (mm, kPa, MPa, N as labelled)."""
    d, t, s = a.data, a.trimmed, a.small
    lines = [f"softgrip material fit: {d.path}"]
    cols = ", ".join(f"{c['header']!r} as {q} [{c['unit']}]" for q, c in d.columns.items())
    lines.append(f"  columns: {cols}" + (f"; ignored {', '.join(map(repr, d.ignored))}" if d.ignored else ""))
    if d.source == "force-displacement":
        lines.append(f"  specimen: gauge length {d.gauge_length * 1e3:g} mm, width {d.width * 1e3:g} mm, thickness "
                     f"{d.thickness * 1e3:g} mm (section {d.area * 1e6:g} mm^2); strain = dL / L, stress = F / (w t)")
        noise = f"{t.noise * d.area:.3g} N ({t.noise / 1e3:.3g} kPa)"
    else:
        noise = f"{t.noise / 1e3:.3g} kPa"
    lines.append(f"  {len(d.strain)} rows, {len(t.strain)} fitted; point-to-point noise {noise}, "
                 f"{100 * t.noise / t.peak:.2g} % of the peak")
    if t.slack:
        where = (f"{t.slack['displacement_m'] * 1e3:.3g} mm of crosshead travel" if d.source == "force-displacement"
                 else f"{_pct(t.slack['strain'])} of strain")
        lines.append(f"  slack trimmed: {t.slack['points']} points, {where} before the specimen took load "
                     f"(up to line {t.slack['last_line']}); zero strain where the start extrapolates to zero stress")
    else:
        lines.append("  no slack at the start")
    lines.append(f"  {'fracture trimmed: ' if t.fracture else ''}{t.end_note}")
    lines += ["", f"small strain (the paper's chain, Eqs. 13, 14, 9; ± = 95 %):",
              f"  E   = {s.youngs / 1e6:.5g} ± {Z95 * s.youngs_stderr / 1e6:.2g} MPa  initial tangent of a quadratic "
              f"over {_pct(s.strain_range[0])}-{_pct(s.strain_range[1])} strain ({s.points} points)",
              f"  G   = E / (2 (1 + {s.poisson:g})) = {s.shear / 1e6:.5f} MPa",
              f"  C10 = G / 2 = {s.c10 / 1e6:.5f} MPa, D1 = 0 (incompressible)"]
    if a.chain_error:
        errs = ", ".join(f"{v * 100:+.1f} % at {k * 100:g} %" for k, v in a.chain_error.items())
        lines.append(f"  this Neo-Hookean against the data: {errs} strain")
    lines += ["", "fits to the whole curve (nominal stress vs stretch, least squares, free zero of strain; ± = 95 %):"]
    for f in a.fits:
        mark = "*" if f is a.chosen else " "
        params = ", ".join(f"{n} = {_value(v, e, u)}" for n, v, e, u in zip(f.names, f.values, f.stderr, f.units))
        w = f.within
        band = (f"{_pct(w['from_strain'])}-{_pct(w['to_strain'])}" + (" (all)" if w["whole_range"] else "")
                if w["from_strain"] is not None else "nowhere")
        lines.append(f" {mark}{f.key:<14} {params}")
        lines.append(f"  {'':<14} rms {f.rms / 1e3:.3g} kPa ({_pct(f.rms_relative)} of peak), BIC {f.bic:.1f}, "
                     f"within 5 %: {band}, G0 = {f.law.shear_modulus / 1e6:.4g} MPa, zero shift "
                     f"{_pct(f.shift)} ± {_pct(Z95 * f.shift_stderr)}" + ("" if f.valid else f"; REJECTED: {'; '.join(f.problems)}"))
    lines += ["", f"recommended: {a.chosen.key} - {a.reason}",
              f"  (5 % is judged against the smoothed data where its noise allows: from {_pct(a.reference.resolvable_from)} strain)"]
    return "\n".join(lines)
