"""A pseudo-terminal that behaves like a Mega's USB bridge (the 16U2): DTR from the termios, bytes in USB packets."""
from __future__ import annotations

import errno
import os
import select
import termios
import tty

USB_FLUSH_S = 256 * 256 / 16e6   # the 16U2 firmware's flush timer (Timer0 overflow at clk/256): 4.1 ms
USB_NEARLY_FULL = 96             # ... or when this many bytes wait in its 128-byte buffer


class PtyPort:
    """The master end of a pty; programs (pyserial, avrdude, the softgrip CLI) open `path`, the slave end.

    A pty has no modem lines (TIOCMGET/TIOCMSET fail with ENOTTY), but its termios is shared by both ends, so the
    DTR line is derived the way the kernel's tty layer drives it on a USB serial port: raised when a program opens
    the port, dropped on the last close if HUPCL is set (kept if it is clear), dropped while the speed is B0 (the
    POSIX hang-up) and raised again when a real speed is set. Each rise is the Mega's auto-reset."""

    def __init__(self, link: str | None = None):
        self.master, slave = os.openpty()
        tty.setraw(slave)                      # no echo, no CR/LF mangling before the client sets raw itself
        attrs = termios.tcgetattr(slave)
        attrs[2] |= termios.HUPCL              # a serial port's default (the pty driver's own default lacks it)
        termios.tcsetattr(slave, termios.TCSANOW, attrs)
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
        self.dtr = False                       # the DTR line as the bridge sees it
        self.readable = False                  # the host has written bytes not read yet
        self.dropped = 0                       # MCU bytes discarded because nobody had the port open
        self._tx = bytearray()                 # MCU bytes waiting in the bridge for the next USB packet
        self._tx_since = 0.0                   # emulated time the oldest waiting byte arrived
        self._poller = select.poll()
        self._poller.register(self.master, select.POLLIN)

    def poll_dtr(self) -> bool:
        """Polls the open state and the DTR line; returns True exactly when DTR has just risen (the auto-reset edge)."""
        events = self._poller.poll(0)
        mask = events[0][1] if events else 0
        self.readable = bool(mask & select.POLLIN)
        if mask & select.POLLHUP:
            if not self.is_open:
                return False
            # the last program closed the port: with HUPCL DTR drops, without it DTR keeps the level the last
            # termios gave it (a speed set just before the close, as after a B0 pulse, still counts as a rise)
            self.is_open = False
            self._tx.clear()
            attrs = termios.tcgetattr(self.master)
            dtr = not attrs[2] & termios.HUPCL and attrs[5] != termios.B0
        else:
            if not self.is_open:
                self.is_open = True
                termios.tcflush(self.master, termios.TCIOFLUSH)   # stale bytes of an earlier session are gone
            dtr = termios.tcgetattr(self.master)[5] != termios.B0
        rose = dtr and not self.dtr
        self.dtr = dtr
        return rose

    def read(self) -> bytes:
        """Bytes the host wrote since the last call."""
        if not self.is_open or not self.readable:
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
        self.readable = False
        return b"".join(chunks)

    def write(self, data: bytes, now: float) -> None:
        """Hands MCU bytes to the bridge at emulated time `now` (s); they reach the host in the bridge's USB packets."""
        if not self.is_open or not self.dtr:
            self.dropped += len(data)
            return
        if not self._tx:
            self._tx_since = now
        self._tx += data
        self.flush_due(now)

    def flush_due(self, now: float) -> None:
        """Sends the waiting bytes when the bridge would at emulated time `now` (s): its flush timer expired or its
        buffer is nearly full.
        """
        if self._tx and (len(self._tx) >= USB_NEARLY_FULL or now - self._tx_since >= USB_FLUSH_S):
            self.flush()

    def flush(self, wait: float = 1.0) -> None:
        """Writes the waiting bytes towards the host; waits at most `wait` seconds for room, drops (and counts) the
        rest.
        """
        view = memoryview(bytes(self._tx))
        self._tx.clear()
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

    def close(self) -> None:
        """Closes the pty and removes the link."""
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)
        try:
            os.close(self.master)
        except OSError:
            pass
