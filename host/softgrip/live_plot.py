"""A live matplotlib window of pressure, setpoint and duty, refreshed at 20 Hz."""
from __future__ import annotations

import time
from collections import deque

import numpy as np

from .errors import SoftgripError


class LivePlot:
    """Keeps the last `window` seconds of telemetry and redraws them at `refresh_hz`."""

    def __init__(self, dev, window: float = 10.0, refresh_hz: float = 20.0):
        self.dev = dev
        self.window = window
        self.period = 1.0 / refresh_hz
        self.buf: deque = deque()

    def run(self, seconds: float | None = None) -> None:
        """Shows the window until it is closed or for `seconds` s, redrawing the last `window` s of pressure, setpoint
        (kPa) and duty (%).
        """
        try:
            import matplotlib.pyplot as plt
        except ImportError as exc:
            raise SoftgripError(f"live plot needs matplotlib: {exc}") from None
        n = self.dev.channels
        fig, (ax_p, ax_d) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
        lines_p = [ax_p.plot([], [], label=f"ch{i + 1}")[0] for i in range(n)]
        lines_s = [ax_p.plot([], [], "--", color=lines_p[i].get_color(), lw=0.8)[0] for i in range(n)]
        lines_d = [ax_d.plot([], [], color=lines_p[i].get_color())[0] for i in range(n)]
        ax_p.set_ylabel("pressure [kPa] (dashed: setpoint)")
        ax_d.set_ylabel("valve duty [%]")
        ax_d.set_xlabel("time [s]")
        ax_p.legend(loc="upper left")
        ax_d.set_ylim(-2, 102)
        plt.show(block=False)
        t0 = time.monotonic()
        while plt.fignum_exists(fig.number) and (seconds is None or time.monotonic() - t0 < seconds):
            frames = self.dev.drain_telemetry()
            self.buf.extend(frames)
            if self.buf:
                tend = self.buf[-1].time
                while self.buf and self.buf[0].time < tend - self.window:
                    self.buf.popleft()
                t = np.array([f.time for f in self.buf])
                p = np.array([f.pressure for f in self.buf]) / 1e3
                s = np.array([f.setpoint for f in self.buf]) / 1e3
                d = np.array([f.duty for f in self.buf]) * 100
                for i in range(n):
                    lines_p[i].set_data(t, p[:, i])
                    lines_s[i].set_data(t, s[:, i])
                    lines_d[i].set_data(t, d[:, i])
                ax_p.set_xlim(max(t[0], tend - self.window), tend + 1e-3)
                top = max(10.0, float(np.nanmax(np.r_[p.ravel(), s.ravel()])) * 1.1)
                ax_p.set_ylim(-2, top)
            fig.canvas.draw_idle()
            plt.pause(self.period)
        plt.close(fig)
