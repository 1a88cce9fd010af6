"""Recording telemetry into a log while something else happens (a wait, an experiment)."""
from __future__ import annotations

import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import asdict

from .client import Device
from .logs import LogWriter


# Holds Ctrl-C back until the block is done, then delivers it: frames taken from the device's queue are written
# before a KeyboardInterrupt can leave them nowhere (the block waits at most one pump's timeout). Main thread
# only (where Python delivers signals); elsewhere the block runs as it is.
@contextmanager
def _ctrl_c_after():
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hit = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: hit.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        if hit and callable(old):
            old(signal.SIGINT, None)
        elif hit and old == signal.SIG_DFL:
            signal.raise_signal(signal.SIGINT)


class Recorder:
    """Moves every telemetry frame from the device's queue into a LogWriter; call pump() often."""

    def __init__(self, dev: Device, path, rate_hz: float, meta: dict | None = None, angle_source=None):
        self.dev = dev
        self.rate_hz = rate_hz
        self.angle_source = angle_source
        info = {"firmware": asdict(dev.identity) if dev.identity else None, "telemetry_rate_Hz": rate_hz,
                "port": dev.port, "settings": dev.settings()}
        info.update(meta or {})
        # the firmware's telemetry duty is the one its controller computed; with 2/2 pairs it logs the exhaust's
        self.writer = LogWriter(path, dev.channels, info, angles=angle_source is not None,
                                exhaust=float((info["settings"] or {}).get("exhaust_valve", 0.0)) >= 0.5,
                                duty_logged="commanded")
        self.frames = 0
        self.dev.drain_telemetry()
        self.dev.set_telemetry_rate(rate_hz)

    def pump(self, wait: float = 0.05) -> int:
        """Writes what has arrived; waits up to `wait` s for the first frame. Returns the frames written. Ctrl-C
        meanwhile takes effect when the frames are written.
        """
        with _ctrl_c_after():
            first = self.dev.read_telemetry(timeout=wait)
            batch = [first] if first is not None else []
            batch += self.dev.drain_telemetry()
            if batch:
                angles = self.angle_source(batch) if self.angle_source else None
                self.writer.write(batch, angles)
                self.frames += len(batch)
        return len(batch)

    def run_for(self, seconds: float, tick=None) -> None:
        """Records for `seconds` s (calling tick(elapsed) between pumps, elapsed in s, if given)."""
        t0 = time.monotonic()
        while (elapsed := time.monotonic() - t0) < seconds:
            self.pump(min(0.05, seconds - elapsed))
            if tick:
                tick(elapsed)

    def close(self, **extra) -> None:
        """Stops telemetry, writes every frame still queued, closes the log (also after Ctrl-C or unplug)."""
        with _ctrl_c_after():
            try:
                self.dev.set_telemetry_rate(0)
            except Exception:
                pass
            rest = self.dev.drain_telemetry()
            if rest:
                self.writer.write(rest, self.angle_source(rest) if self.angle_source else None)
                self.frames += len(rest)
            self.writer.close(device_gaps=self.dev.gaps, rx_decode_errors=self.dev.decode_errors,
                              host_frame_errors=self.dev.decoder.errors, **extra)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(interrupted=exc_type is not None)
