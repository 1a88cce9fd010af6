"""Cleaning a raw tensile curve: sanity checks, slack at the start and fracture at the end.

Slack: while the specimen is not yet taut the force stays in the noise; zero strain is put where the
curve's start (a quadratic over the first 10 % strain after it takes load) meets zero stress (the usual
toe compensation), and the points before it are dropped. Fracture: a record that ends below half its
peak broke; everything after the peak is dropped. Anything else that is not one rising loading curve
is refused with the place where it goes wrong.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SoftgripError
from .tensile import TensileData

MIN_POINTS = 20           # fewest points a fit is attempted on (the 2-term Ogden has 4 parameters)
MAX_NOISE = 0.05          # point-to-point scatter, as a fraction of the peak, above which data are refused
TOE_WINDOW = 0.10         # strain span after take-up used to find where the curve meets zero stress
START_FRACTION = 0.05     # a record whose first point carries more than this of the peak misses its start


@dataclass
class Trimmed:
    """The loading curve that is fitted, plus what was cut off and why."""
    strain: np.ndarray        # engineering strain from the toe-compensated zero
    stress: np.ndarray        # nominal stress, Pa
    line: np.ndarray          # file line of each kept point
    keep: np.ndarray          # indices of the kept points in the raw data
    zero_strain: float        # raw strain (file's origin) taken as zero strain
    zero_stderr: float        # its standard error from the start's quadratic (a prior for the fits' zero shift)
    noise: float              # point-to-point stress scatter (rms estimate), Pa
    peak: float               # peak stress, Pa
    slack: dict | None        # {"points", "strain", "displacement_m", "last_line"} when slack was trimmed
    fracture: dict | None     # {"points", "strain", "stress", "line", "drop_to"} when a break was trimmed
    end_note: str             # how the record ends (fracture or not)


def noise_level(y: np.ndarray) -> float:
    """Robust rms of white noise in y (same unit as y) from second differences (insensitive to the curve's own bend and
    to kinks).
    """
    d2 = np.diff(y, 2)
    if d2.size < 3:
        return 0.0
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


def pct(strain: float) -> str:
    """Percent text of a strain."""
    return f"{100.0 * strain:.3g} %"


def trim(data: TensileData) -> Trimmed:
    """Checks and trims a raw curve; raises SoftgripError with the location of anything that is not one loading ramp."""
    x, y, line, name = data.strain, data.stress, data.line, data.path.rsplit("/", 1)[-1]
    n = len(x)
    if n < MIN_POINTS:
        raise SoftgripError(f"{name}: too few points ({n}); a fit needs at least {MIN_POINTS}")
    span = float(np.max(x) - np.min(x))
    if span <= 0:
        raise SoftgripError(f"{name}: the strain (displacement) column never changes")
    back = np.maximum.accumulate(x) - x
    bad = np.flatnonzero(back > 1e-3 * span)
    if bad.size:
        i = bad[0]
        raise SoftgripError(f"{name} line {line[i]}: non-monotonic strain, it falls from {pct(np.max(x[:i]))} to "
                            f"{pct(x[i])}; the file must hold one loading ramp (cut unloading or cycles)")
    if np.min(y) < -np.max(y):
        i = int(np.argmin(y))
        raise SoftgripError(f"{name} line {line[i]}: negative force ({y[i] * data.area:.4g} N); tension must be "
                            f"positive (does the machine record it as negative? negate the column)")
    i_peak = int(np.argmax(y))
    peak = float(y[i_peak])
    if peak <= 0:
        raise SoftgripError(f"{name}: no tensile load in the record (peak force {peak * data.area:.4g} N)")
    noise = noise_level(y)
    if noise > MAX_NOISE * peak:
        raise SoftgripError(f"{name}: noisy data, point-to-point force scatter {noise * data.area:.3g} N rms is "
                            f"{100 * noise / peak:.1f} % of the {peak * data.area:.3g} N peak (limit {100 * MAX_NOISE:g} %); "
                            f"filter or re-record")
    floor = 5.0 * noise + 0.02 * peak
    neg = np.flatnonzero(y[: i_peak + 1] < -floor)
    if neg.size:
        i = neg[0]
        raise SoftgripError(f"{name} line {line[i]}: negative force {y[i] * data.area:.4g} N at strain {pct(x[i])} "
                            f"(below the noise by more than {floor * data.area:.3g} N): compression or a zero offset")
    i_end, fracture, end_note = _find_fracture(x, y, line, i_peak, peak, noise, name, data.area)
    _check_rising(x[: i_end + 1], y[: i_end + 1], line, noise, peak, name)
    zero, zero_stderr, slack = _find_zero(x[: i_end + 1], y[: i_end + 1], line, noise, peak, name, data.gauge_length)
    keep = np.flatnonzero(x[: i_end + 1] > zero)
    if keep.size < MIN_POINTS:
        raise SoftgripError(f"{name}: too few points ({keep.size}) left after trimming slack and fracture; "
                            f"a fit needs at least {MIN_POINTS}")
    if slack is not None:
        slack["points"] = int(np.sum(x[: i_end + 1] <= zero))
    if fracture is not None:
        fracture["strain"] -= zero
        end_note = (f"fracture at strain {pct(fracture['strain'])}, {fracture['stress'] / 1e6:.4g} MPa (line "
                    f"{fracture['line']}): the {fracture['points']} points after it trimmed")
    else:
        end_note = f"no fracture in the record: it ends at strain {pct(x[i_end] - zero)}" + end_note
    return Trimmed(x[keep] - zero, y[keep], line[keep], keep, zero, zero_stderr, noise, peak, slack, fracture, end_note)


# Finds a break at the end: returns the last index kept, the fracture record (or None) and how the curve ends.
def _find_fracture(x, y, line, i_peak, peak, noise, name, area):
    n = len(x)
    if i_peak == n - 1:
        return i_peak, None, " at its peak"
    after = y[i_peak + 1:]
    if y[-1] < 0.5 * peak:
        j = i_peak + 1 + int(np.flatnonzero(after < 0.5 * peak)[0])
        if x[j] - x[i_peak] > 0.05 * max(x[i_peak] - x[0], 1e-12):
            raise SoftgripError(f"{name} line {line[j]}: the force falls gradually after its peak at strain "
                                f"{pct(x[i_peak])} (line {line[i_peak]}) to half at {pct(x[j])}: tearing or grip slip, "
                                f"not a clean break; cut the record at line {line[i_peak]}")
        fracture = {"points": int(n - 1 - i_peak), "strain": float(x[i_peak]), "stress": float(y[i_peak]),
                    "line": int(line[i_peak]), "drop_to": float(y[j])}
        return i_peak, fracture, ""
    fall = peak - float(np.min(after))
    if fall > max(6.0 * noise, 0.02 * peak):
        j = i_peak + 1 + int(np.argmin(after))
        raise SoftgripError(f"{name} line {line[j]}: non-monotonic data, the force falls {100 * fall / peak:.1f} % after "
                            f"its peak at strain {pct(x[i_peak])} without breaking ({fall * area:.3g} N): tearing or "
                            f"grip slip; cut the record at line {line[i_peak]}")
    return n - 1, None, " within the noise of its peak"


# Refuses a curve whose stress falls (beyond the noise) before the end: grip slip or tearing mid-test.
def _check_rising(x, y, line, noise, peak, name):
    top = np.maximum.accumulate(y)
    dip = top - y
    bad = np.flatnonzero(dip > np.maximum(max(8.0 * noise, 0.01 * peak), 0.03 * top))
    if bad.size:
        i = bad[0]
        raise SoftgripError(f"{name} line {line[i]}: non-monotonic data, the stress falls {100 * dip[i] / top[i]:.1f} % "
                            f"at strain {pct(x[i])} and rises again: grip slip or tearing during the test")


# Finds zero strain (and its standard error): where the start of the loaded curve extrapolates to zero stress; and the slack.
def _find_zero(x, y, line, noise, peak, name, gauge_length):
    floor = max(5.0 * noise, 0.01 * peak)
    low = np.flatnonzero(y <= floor)
    i_rise = int(low[-1] + 1) if low.size else 0
    if i_rise == 0 and y[0] > START_FRACTION * peak:
        raise SoftgripError(f"{name} line {line[0]}: no linear start, the first point already carries "
                            f"{100 * y[0] / peak:.0f} % of the peak stress: the record misses the start of the test")
    window = np.flatnonzero((np.arange(len(x)) >= i_rise) & (x <= x[i_rise] + TOE_WINDOW))
    if window.size < 6:
        raise SoftgripError(f"{name}: no linear start, only {window.size} points in the first {pct(TOE_WINDOW)} strain "
                            f"after the specimen takes load (line {line[i_rise]}); sample the start more densely")
    coef, cov = np.polyfit(x[window], y[window], 2, cov="unscaled")
    c2, c1, c0 = coef
    roots = np.roots([c2, c1, c0]) if abs(c2) > 0 else np.array([-c0 / c1])
    roots = roots[np.isreal(roots)].real
    slope = c1 + 2 * c2 * roots
    roots = roots[slope > 0]
    if roots.size == 0:
        raise SoftgripError(f"{name} line {line[i_rise]}: no linear start, the first {pct(TOE_WINDOW)} strain after "
                            f"take-up does not rise from zero stress")
    zero = float(roots[np.argmin(np.abs(roots - x[i_rise]))])
    s2 = float(np.sum((np.polyval(coef, x[window]) - y[window]) ** 2) / max(window.size - 3, 1))
    grad = -np.array([zero ** 2, zero, 1.0]) / (c1 + 2 * c2 * zero)   # d(root)/d(c2, c1, c0)
    zero_stderr = max(float(np.sqrt(max(s2 * grad @ cov @ grad, 0.0))), 1e-5)
    if abs(zero - x[i_rise]) > TOE_WINDOW:
        raise SoftgripError(f"{name} line {line[i_rise]}: no linear start, the curve's start extrapolates to zero "
                            f"stress {pct(abs(zero - x[i_rise]))} away from where it takes load")
    slack = None
    if zero - x[0] > 2e-3:
        slack = {"points": 0, "strain": float(zero - x[0]), "displacement_m": float((zero - x[0]) * gauge_length),
                 "last_line": int(line[max(i_rise - 1, 0)])}
    return zero, zero_stderr, slack
