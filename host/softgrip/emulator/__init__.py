"""The emulated softgrip board: real firmware in simavr (or the native core) on a pty, closed through the plant."""
from .emulator import TICK_BUDGET, TICK_CYCLES, Emulator, EmulatorStats, parse_speed
from .faults import FAULTS, parse_fault

__all__ = ["Emulator", "EmulatorStats", "FAULTS", "TICK_BUDGET", "TICK_CYCLES", "parse_fault", "parse_speed"]
