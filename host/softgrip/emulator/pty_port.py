"""A pseudo-terminal that behaves like a Mega on USB: raw bytes, auto-reset when a program opens the port."""
from __future__ import annotations

import errno
import os
import select
import termios
import tty


class PtyPort:
    """The master end of a pty; programs (pyserial, avrdude, the softgrip CLI) open `path`, the slave end."""

    def __init__(self, link: str | None = None):
        self.master, slave = os.openpty()
        tty.setraw(slave)                      # no echo, no CR/LF mangling before the client sets raw itself
        self.path = os.ttyname(slave)
        os.close(slave)                        # nobody holds the slave: the master sees POLLHUP until it is opened
        os.set_blocking(self.master, False)
        self.link = link
        if link:
            if os.path.lexists(link):
                if not os.path.islink(link):
                    raise FileExistsError(f"{link} exists and is not a symlink")
                os.unlink(link)
            os.symlink(self.path, link)
        self.is_open = False
        self.dropped = 0                       # MCU bytes discarded because nobody had the port open
        self._poller = select.poll()
        self._poller.register(self.master, select.POLLIN)

    # Polls the open state; returns True exactly when a program has just opened the port (the DTR edge).
    def poll_opened(self) -> bool:
        events = self._poller.poll(0)
        hup = any(ev & select.POLLHUP for _, ev in events)
        was = self.is_open
        self.is_open = not hup
        if self.is_open and not was:
            termios.tcflush(self.master, termios.TCIOFLUSH)
            return True
        return False

    # Bytes the host wrote since the last call.
    def read(self) -> bytes:
        if not self.is_open:
            return b""
        chunks = []
        while True:
            try:
                data = os.read(self.master, 65536)
            except BlockingIOError:
                break
            except OSError as exc:
                if exc.errno == errno.EIO:     # the slave closed between poll and read
                    break
                raise
            if not data:
                break
            chunks.append(data)
            if len(data) < 65536:
                break
        return b"".join(chunks)

    # Writes MCU bytes towards the host; waits at most `wait` seconds for room, drops (and counts) the rest.
    def write(self, data: bytes, wait: float = 1.0) -> None:
        if not self.is_open:
            self.dropped += len(data)
            return
        view = memoryview(data)
        waited = False
        while view:
            try:
                n = os.write(self.master, view)
                view = view[n:]
            except BlockingIOError:
                if waited:
                    self.dropped += len(view)
                    return
                select.select([], [self.master], [], wait)
                waited = True
            except OSError as exc:
                if exc.errno == errno.EIO:
                    self.dropped += len(view)
                    return
                raise

    # Closes the pty and removes the link.
    def close(self) -> None:
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)
        try:
            os.close(self.master)
        except OSError:
            pass
