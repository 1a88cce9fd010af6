"""`make bench` / `python -m softgrip.bench`: every performance figure in one table and build/bench.json.

Each module in this package that defines `run() -> list[Figure]` contributes rows. Figures are measured,
never timed inside tests; where a ratio makes sense the module measures its own baseline in the same run.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class Figure:
    """One benchmark figure: what was measured, its value and unit, the target, whether it is met, the same-run baseline
    and a note.
    """
    name: str                    # what was measured, e.g. "host decode rate"
    value: float                 # the measurement
    unit: str                    # e.g. "frames/s"
    target: str = ""             # the anchor or limit it is judged against, e.g. ">= 100000"
    ok: bool | None = None       # whether the target is met (None: no target)
    baseline: str = ""           # what it was compared with in the same run, e.g. "struct loop 2.1x slower"
    note: str = ""

    def as_dict(self) -> dict:
        """The figure as a dict (for the JSON file)."""
        return asdict(self)
