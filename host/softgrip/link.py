"""The frame link to a softgrip board: a reader thread that decodes frames, acked commands with retries,
replies to requests, and the telemetry queue with its gap count."""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import serial

from . import protocol as P
from .errors import SoftgripError
from .frame_queue import BatchQueue
from .protocol.codec import DecodeError
from .protocol.telemetry import MSG_ID as TELEMETRY_ID
from .protocol.telemetry import Telemetry, TelemetryDecoder

_ACK = P.MESSAGES["ACK"].id
# Commands whose work takes longer than a frame's round trip (EEPROM writes: ~3.4 ms a byte on the AVR).
SLOW_COMMANDS = {"SAVE_SETTINGS": 3.0, "RESET_SETTINGS": 1.0}
_REPLIES = {P.MESSAGES[n].id for n in ("IDENTIFY", "SETTING", "STATUS")}


class CommandRefused(SoftgripError):
    """The board answered a command with a nack."""

    def __init__(self, command: str, status: int):
        self.command = command
        self.status = status
        name = P.Status(status).name if status in P.Status._value2member_map_ else f"code {status}"
        super().__init__(f"the board refused {command}: {name}")


class DeviceLost(SoftgripError):
    """The link went away (unplugged, closed by the other end)."""


@dataclass
class _Pending:
    msg_id: int
    event: threading.Event = field(default_factory=threading.Event)
    status: int | None = None


class FrameLink:
    """Frames to and from one board over a pyserial object; thread-safe. `ack_timeout` in s."""

    def __init__(self, link: serial.SerialBase, port: str = "", ack_timeout: float = 0.25, retries: int = 3):
        self.serial = link
        self.port = port
        self.ack_timeout = ack_timeout
        self.retries = retries
        self.decoder = P.FrameDecoder()
        self.telemetry_decoder = TelemetryDecoder()
        self.telemetry = BatchQueue()          # Telemetry frames in order; None once the link is lost
        self.gaps = 0                     # telemetry frames missing (counter jumps)
        self.decode_errors = 0            # verified frames whose payload did not fit their message
        self.error: Exception | None = None
        self.closing = threading.Event()
        self._subscribers: list[Callable[[Telemetry], None]] = []
        self._lost_hooks: list[Callable[[], None]] = []
        self._send_lock = threading.Lock()
        self._command_lock = threading.RLock()   # one command (and its reply) at a time
        self._seq = 0
        self._pending: dict[int, _Pending] = {}
        self._replies: dict[int, dict] = {}
        self._reply_event = threading.Condition()
        self._last_counter: int | None = None
        self._reader = threading.Thread(target=self._read_loop, name="softgrip-reader", daemon=True)
        self._reader.start()

    def close(self) -> None:
        """Stops the reader thread and closes the serial port."""
        if self.closing.is_set():
            return
        self.closing.set()
        self._reader.join(timeout=1.0)
        try:
            self.serial.close()
        except Exception:
            pass

    def subscribe(self, callback: Callable[[Telemetry], None]) -> None:
        """Calls callback(telemetry) from the reader thread for every telemetry frame."""
        self._subscribers.append(callback)

    def on_lost(self, hook: Callable[[], None]) -> None:
        """Calls hook() from the reader thread when the link goes away."""
        self._lost_hooks.append(hook)

    def raise_if_lost(self) -> None:
        """Raises the error that ended the link (DeviceLost), if any."""
        if self.error is not None:
            raise self.error

    # ------------------------------------------------------------------ reader
    def _read_loop(self) -> None:
        while not self.closing.is_set():
            try:
                data = self.serial.read(max(1, self.serial.in_waiting))
            except (serial.SerialException, OSError, TypeError, AttributeError) as exc:
                if not self.closing.is_set():
                    self._lost(exc)
                return
            if data:
                self._dispatch(self.decoder.feed(data), time.time())

    def _dispatch(self, frames: list[P.Frame], now: float) -> None:
        received = []                    # telemetry of this read, queued in one go
        decode = self.telemetry_decoder.decode
        for fr in frames:
            if fr.msg_id == TELEMETRY_ID:
                try:
                    t = decode(fr.payload, now)
                except DecodeError:
                    self.decode_errors += 1
                    continue
                self._count_gap(t.counter)
                received.append(t)
                for cb in self._subscribers:
                    cb(t)
            elif fr.msg_id == _ACK:
                if len(fr.payload) != 3:
                    self.decode_errors += 1
                    continue
                ack_seq, ack_id, status = fr.payload
                pending = self._pending.get(ack_seq)
                if pending is not None and pending.msg_id == ack_id:
                    pending.status = status
                    pending.event.set()
            elif fr.msg_id in _REPLIES:
                try:
                    _, values = P.decode_payload(fr.msg_id, fr.payload)
                except DecodeError:
                    self.decode_errors += 1
                    continue
                with self._reply_event:
                    self._replies[fr.msg_id] = values
                    self._reply_event.notify_all()
            else:
                self.decode_errors += 1
        self.telemetry.extend(received)

    def _count_gap(self, counter: int) -> None:
        if self._last_counter is not None:
            missing = (counter - self._last_counter - 1) & 0xFFFF
            if missing and missing < 0x8000:
                self.gaps += missing
        self._last_counter = counter

    def _lost(self, exc: Exception) -> None:
        self.error = DeviceLost(f"lost the board on {self.port}: {exc}".splitlines()[0])
        for hook in self._lost_hooks:
            hook()
        for p in list(self._pending.values()):
            p.event.set()
        with self._reply_event:
            self._reply_event.notify_all()
        self.telemetry.put(None)

    # ------------------------------------------------------------------ sending
    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFF
        return self._seq

    def send(self, name: str, seq: int | None = None, **values) -> int:
        """Sends one frame without waiting for its ack; returns its sequence number."""
        self.raise_if_lost()
        spec = P.MESSAGES[name]
        payload = P.encode_payload(name, **values)
        with self._send_lock:
            seq = self._next_seq() if seq is None else seq
            try:
                self.serial.write(P.encode_frame(seq, spec.id, payload))
            except (serial.SerialException, OSError) as exc:
                self._lost(exc)
                raise self.error from None
        return seq

    def wait_reply(self, msg_id: int, timeout: float) -> dict | None:
        """The next reply of message msg_id within timeout s, or None."""
        deadline = time.monotonic() + timeout
        with self._reply_event:
            while msg_id not in self._replies:
                left = deadline - time.monotonic()
                if left <= 0 or self.error is not None:
                    return None
                self._reply_event.wait(left)
            return self._replies.pop(msg_id)

    def command(self, name: str, reply: str | None = None, **values) -> dict | None:
        """Sends a command and waits for its ack, retrying on silence; raises CommandRefused on a nack."""
        with self._command_lock:
            return self._command(name, reply, values)

    def _command(self, name: str, reply: str | None, values: dict) -> dict | None:
        spec = P.MESSAGES[name]
        try:
            P.encode_payload(name, **values)
        except ValueError as exc:
            raise SoftgripError(f"{name}: {exc}") from None
        with self._send_lock:
            seq = self._next_seq()
            pending = _Pending(spec.id)
            self._pending[seq] = pending
        reply_id = P.MESSAGES[reply].id if reply else None
        try:
            for _ in range(self.retries + 1):
                if reply_id is not None:
                    with self._reply_event:
                        self._replies.pop(reply_id, None)
                self.send(name, seq, **values)
                if pending.event.wait(max(self.ack_timeout, SLOW_COMMANDS.get(name, 0.0))):
                    break
            self.raise_if_lost()
            if pending.status is None:
                raise SoftgripError(f"no answer from the board to {name} after {self.retries + 1} tries")
            if pending.status != P.Status.OK:
                raise CommandRefused(name, pending.status)
            if reply_id is not None:
                got = self.wait_reply(reply_id, self.ack_timeout)
                if got is None:
                    raise SoftgripError(f"the board acked {name} but sent no {reply}")
                return got
            return None
        finally:
            self._pending.pop(seq, None)
