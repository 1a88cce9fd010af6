"""The host session on a board: opening it arms the board's link watchdog, a heartbeat thread keeps it fed."""
from __future__ import annotations

import threading

from .errors import SoftgripError
from .link import FrameLink


class Session:
    """Opens and closes the board's session over a FrameLink and sends its heartbeats."""

    def __init__(self, link: FrameLink):
        self.link = link
        self._open = threading.Event()
        self._heartbeat: threading.Thread | None = None
        link.on_lost(self._open.clear)

    @property
    def is_open(self) -> bool:
        """True while a host session is open on the board."""
        return self._open.is_set()

    def open(self, heartbeat_period: float) -> None:
        """Opens the session and sends HEARTBEAT every heartbeat_period s until it is closed."""
        self.link.command("SESSION", open=1)
        self._open.set()
        if self._heartbeat is None or not self._heartbeat.is_alive():
            self._heartbeat = threading.Thread(target=self._beat, args=(heartbeat_period,),
                                               name="softgrip-heartbeat", daemon=True)
            self._heartbeat.start()

    def close(self) -> None:
        """Closes the session: the board's link watchdog is disarmed, the channels keep their state."""
        self._open.clear()
        self.link.command("SESSION", open=0)

    def _beat(self, period: float) -> None:
        while self._open.is_set() and not self.link.closing.wait(period):
            if not self._open.is_set():
                return
            try:
                self.link.send("HEARTBEAT")
            except SoftgripError:
                return
