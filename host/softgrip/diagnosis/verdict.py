"""The verdict rules: what counts as at the floor, as significant, as a clear attribution, and the transfer check."""
from __future__ import annotations

import numpy as np
from scipy.stats import wilcoxon

FLOOR_RATIO = 1.5      # held-out RMS within this many noise floors = at the floor
MIN_SHRINK = 0.10      # held-out RMS must fall by at least this fraction to count
P_SIGNIFICANT = 0.05   # one-sided signed-rank test over held-out blocks
TRANSFER_MAX = 1.25    # held-out RMS with the fitted parameters / with parameters refitted on the held-out data
PAIR_GAIN = 0.25       # a pair must cut the best single effect's held-out RMS by this fraction (and significantly)
WEAK_BLOCKS = 8        # fewer held-out blocks than this: the significance test is weak


def significant(before, after) -> tuple[bool, float, float]:
    """Whether `after` shrinks the held-out residual of `before` significantly: (bool, shrink, p-value). One-sided
    Wilcoxon signed-rank test on the log ratio of each held-out block's residual energy, over the blocks the model
    changes at all (ties, e.g. rest where a mechanics effect acts on nothing, carry no evidence): a log ratio weighs
    a quiet block's change like a busy one's, the ranks keep how large each change is.
    """
    shrink = 1.0 - after.hold_rms / before.hold_rms if before.hold_rms > 0 else 0.0
    b, a = before.hold_blocks, after.hold_blocks
    if b is None or a is None or len(a) != len(b) or len(a) == 0:
        return False, float(shrink), 1.0
    moved = np.abs(a - b) > 1e-9 * np.maximum(b, 1e-30)
    if not moved.any():
        return False, float(shrink), 1.0
    ratio = np.log(np.maximum(a[moved], 1e-300) / np.maximum(b[moved], 1e-300))
    p = float(wilcoxon(ratio, alternative="less").pvalue)
    return bool(shrink >= MIN_SHRINK and p < P_SIGNIFICANT), float(shrink), p


def transfer_fails(transfer: float | None, hold_rms: float) -> bool:
    """True when the held-out data want clearly other parameters than the fitting data gave (transfer ratio, held-out
    RMS in floors): a drift or an effect outside the library, whatever the shrink.
    """
    return transfer is not None and transfer > TRANSFER_MAX and hold_rms > FLOOR_RATIO


def grade(gap: float, chosen_rms: float | None, clear: bool) -> tuple[str, str]:
    """Verdict and confidence from the nominal held-out gap (floor units), the chosen model's held-out RMS (floor
    units), and whether the best single effect stands clear of the runner-up.
    """
    if gap <= FLOOR_RATIO:
        return "no significant gap", "high" if gap <= 1.0 else "medium"
    if chosen_rms is None:
        return "unexplained", "low"
    shrink = 1.0 - chosen_rms / gap
    if (chosen_rms <= FLOOR_RATIO * 1.5 and shrink >= 0.5) or shrink >= 0.8:
        return "explained", "high" if clear else "medium"
    if shrink >= 0.6:
        return "explained", "medium"
    return "partly explained", "low"
