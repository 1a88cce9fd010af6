"""The device client: one serial link to a softgrip board, a reader thread, acked commands, telemetry."""
from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import serial

from . import protocol as P
from .errors import SoftgripError
from .protocol.codec import DecodeError
from .protocol.telemetry import MSG_ID as TELEMETRY_ID
from .protocol.telemetry import Telemetry, TelemetryDecoder
from .transport import DEFAULT_BAUD, open_link, resets_on_open

__all__ = ["Device", "CommandRefused", "DeviceLost", "Identity", "Status", "Telemetry"]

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
class Identity:
    protocol_version: int
    firmware_version: str
    git_hash: int
    schema_hash: int
    channels: int
    rx_buffer: int
    tx_buffer: int
    trajectory_points: int
    reset_cause: int
    baud: int
    settings_generation: int = 0   # settings image loaded: EEPROM slot generation % 2; 0 = none valid (defaults)

    # Names of the MCUSR bits set in reset_cause.
    def reset_causes(self) -> list[str]:
        return [c.name for c in P.ResetCause if self.reset_cause >> c.value & 1]


@dataclass
class Status:
    faults: int
    channel_faults: list[int]
    counters: dict
    uptime: float
    tick_max: int
    reset_cause: int

    # Names of the global fault bits set.
    def fault_names(self) -> list[str]:
        return fault_names(self.faults)


# Fault bits that only inform (they never latch the controller); plots and verdicts leave them out.
INFORMATIONAL_FAULTS = (1 << P.Fault.SETTINGS_DEFAULTED) | (1 << P.Fault.WATCHDOG_RESET)


# Names of the global fault bits set in a fault word.
def fault_names(faults: int) -> list[str]:
    return [f.name for f in P.Fault if faults >> f.value & 1]


# Names of the channel fault bits set in a channel fault byte.
def channel_fault_names(bits: int) -> list[str]:
    return [f.name for f in P.ChannelFault if bits >> f.value & 1]


@dataclass
class _Pending:
    msg_id: int
    event: threading.Event = field(default_factory=threading.Event)
    status: int | None = None


class Device:
    """A softgrip board on a serial link. Use Device.open(...) as a context manager."""

    def __init__(self, link: serial.SerialBase, port: str = "", ack_timeout: float = 0.25, retries: int = 3):
        self.link = link
        self.port = port
        self.ack_timeout = ack_timeout
        self.retries = retries
        self.identity: Identity | None = None
        self.decoder = P.FrameDecoder()
        self.telemetry_decoder = TelemetryDecoder()
        self.telemetry: queue.Queue = queue.Queue()
        self.gaps = 0                     # telemetry frames missing (counter jumps)
        self.decode_errors = 0            # verified frames whose payload did not fit their message
        self._subscribers: list[Callable[[Telemetry], None]] = []
        self._send_lock = threading.Lock()
        self._command_lock = threading.RLock()   # one command (and its reply) at a time
        self._seq = 0
        self._pending: dict[int, _Pending] = {}
        self._replies: dict[int, dict] = {}
        self._reply_event = threading.Condition()
        self._last_counter: int | None = None
        self._error: Exception | None = None
        self._closing = threading.Event()
        self._heartbeat: threading.Thread | None = None
        self._session = threading.Event()
        self._reader = threading.Thread(target=self._read_loop, name="softgrip-reader", daemon=True)
        self._reader.start()

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(cls, port: str, baud: int | None = None, timeout: float | None = None, boot_wait: float | None = None,
             resend: float | None = None, check_schema: bool = True) -> "Device":
        """Opens the link, waits for IDENTIFY across the board's auto-reset, checks the schema hash.

        On a serial device (which a stock Mega answers by resetting into its stk500v2 bootloader) nothing is sent
        for `boot_wait` s, because bytes keep the bootloader in its loop for ~5 s more; the firmware announces
        itself when it starts. Only then is IDENTIFY_REQUEST sent, every `resend` s."""
        device = resets_on_open(port)
        timeout = (10.0 if device else 5.0) if timeout is None else timeout
        boot_wait = (1.5 if device else 0.15) if boot_wait is None else boot_wait
        resend = (6.0 if device else 0.3) if resend is None else resend
        link = open_link(port, baud or DEFAULT_BAUD)
        dev = cls(link, port)
        try:
            dev.identity = dev._handshake(timeout, boot_wait, resend)
            if check_schema and dev.identity.schema_hash != P.SCHEMA_HASH:
                raise SoftgripError(
                    f"firmware on {port} speaks schema 0x{dev.identity.schema_hash:08X}, this host 0x{P.SCHEMA_HASH:08X}: "
                    "flash the matching firmware with `softgrip flash`")
        except BaseException:
            dev.close()
            raise
        return dev

    def _handshake(self, timeout: float, boot_wait: float, resend: float) -> Identity:
        # The firmware announces itself after a reset; otherwise it answers IDENTIFY_REQUEST.
        ident = P.MESSAGES["IDENTIFY"].id
        deadline = time.monotonic() + timeout
        reply = self._wait_reply(ident, min(boot_wait, timeout))
        next_send = time.monotonic()
        while reply is None and time.monotonic() < deadline:
            if time.monotonic() >= next_send:
                self._send("IDENTIFY_REQUEST")
                next_send = time.monotonic() + resend
            reply = self._wait_reply(ident, min(0.05, max(0.0, deadline - time.monotonic())))
        if reply is None:
            self._raise_if_lost()
            raise SoftgripError(f"no softgrip firmware answered on {self.port} within {timeout:g} s "
                                "(wrong port or baud, or flash it with `softgrip flash`)")
        return Identity(
            protocol_version=reply["protocol_version"],
            firmware_version=f"{reply['fw_major']}.{reply['fw_minor']}.{reply['fw_patch']}",
            git_hash=reply["git_hash"], schema_hash=reply["schema_hash"], channels=reply["channels"],
            rx_buffer=reply["rx_buffer"], tx_buffer=reply["tx_buffer"],
            trajectory_points=reply["trajectory_points"], reset_cause=reply["reset_cause"], baud=reply["baud"],
            settings_generation=reply["settings_generation"])

    def __enter__(self) -> "Device":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def channels(self) -> int:
        return self.identity.channels if self.identity else 0

    # Ends the session (channels keep their state; the board's link watchdog is disarmed) and closes the link.
    def close(self) -> None:
        if self._closing.is_set():
            return
        if self._session.is_set() and self._error is None:
            try:
                self.end_session()
            except SoftgripError:
                pass
        self._closing.set()
        self._reader.join(timeout=1.0)
        try:
            self.link.close()
        except Exception:
            pass

    # ------------------------------------------------------------------ reader
    def _read_loop(self) -> None:
        while not self._closing.is_set():
            try:
                data = self.link.read(max(1, self.link.in_waiting))
            except (serial.SerialException, OSError, TypeError, AttributeError) as exc:
                if not self._closing.is_set():
                    self._lost(exc)
                return
            if data:
                self._dispatch(self.decoder.feed(data), time.time())

    def _dispatch(self, frames: list[P.Frame], now: float) -> None:
        for fr in frames:
            if fr.msg_id == TELEMETRY_ID:
                try:
                    t = self.telemetry_decoder.decode(fr.payload, now)
                except DecodeError:
                    self.decode_errors += 1
                    continue
                self._count_gap(t.counter)
                self.telemetry.put(t)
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

    def _count_gap(self, counter: int) -> None:
        if self._last_counter is not None:
            missing = (counter - self._last_counter - 1) & 0xFFFF
            if missing and missing < 0x8000:
                self.gaps += missing
        self._last_counter = counter

    def _lost(self, exc: Exception) -> None:
        self._error = DeviceLost(f"lost the board on {self.port}: {exc}".splitlines()[0])
        self._session.clear()
        for p in list(self._pending.values()):
            p.event.set()
        with self._reply_event:
            self._reply_event.notify_all()
        self.telemetry.put(None)

    def _raise_if_lost(self) -> None:
        if self._error is not None:
            raise self._error

    # Resubscribes after a DeviceLost by opening the same port again; returns the new Device.
    def reconnect(self, timeout: float | None = None) -> "Device":
        self.close()
        return Device.open(self.port, self.link.baudrate, timeout)

    # ------------------------------------------------------------------ sending
    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFF
        return self._seq

    def _send(self, name: str, seq: int | None = None, **values) -> int:
        self._raise_if_lost()
        spec = P.MESSAGES[name]
        payload = P.encode_payload(name, **values)
        with self._send_lock:
            seq = self._next_seq() if seq is None else seq
            try:
                self.link.write(P.encode_frame(seq, spec.id, payload))
            except (serial.SerialException, OSError) as exc:
                self._lost(exc)
                raise self._error from None
        return seq

    def _wait_reply(self, msg_id: int, timeout: float) -> dict | None:
        deadline = time.monotonic() + timeout
        with self._reply_event:
            while msg_id not in self._replies:
                left = deadline - time.monotonic()
                if left <= 0 or self._error is not None:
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
                self._send(name, seq, **values)
                if pending.event.wait(max(self.ack_timeout, SLOW_COMMANDS.get(name, 0.0))):
                    break
            self._raise_if_lost()
            if pending.status is None:
                raise SoftgripError(f"no answer from the board to {name} after {self.retries + 1} tries")
            if pending.status != P.Status.OK:
                raise CommandRefused(name, pending.status)
            if reply_id is not None:
                got = self._wait_reply(reply_id, self.ack_timeout)
                if got is None:
                    raise SoftgripError(f"the board acked {name} but sent no {reply}")
                return got
            return None
        finally:
            self._pending.pop(seq, None)

    # ------------------------------------------------------------------ channels
    def _wire_channel(self, ch: int | str | None) -> int:
        if ch is None or ch == "all":
            return P.CHANNEL_ALL
        ch = int(ch)
        if not 1 <= ch <= max(self.channels, 1):
            raise SoftgripError(f"channel {ch} does not exist (the board has channels 1..{self.channels})")
        return ch - 1

    def set_pressure(self, ch, pa: float) -> None:
        self.command("SET_PRESSURE", channel=self._wire_channel(ch), pressure=round(pa))

    def set_duty(self, ch, fraction: float) -> None:
        if not 0.0 <= fraction <= 1.0:
            raise SoftgripError(f"duty {fraction * 100:g} % is outside 0..100 %")
        self.command("SET_DUTY", channel=self._wire_channel(ch), duty=fraction)

    def vent(self, ch=None) -> None:
        self.command("SET_MODE", channel=self._wire_channel(ch), mode=P.Mode.VENT)

    def set_mode(self, ch, mode: P.Mode) -> None:
        self.command("SET_MODE", channel=self._wire_channel(ch), mode=int(mode))

    def set_bangbang(self, ch, setpoint_pa: float, band_pa: float) -> None:
        self.command("SET_BANGBANG", channel=self._wire_channel(ch), setpoint=round(setpoint_pa), band=round(band_pa))

    def load_trajectory(self, ch, times_s, pressures_pa) -> None:
        times = np.asarray(times_s, dtype=float)
        pressures = np.asarray(pressures_pa, dtype=float)
        n_max = self.identity.trajectory_points if self.identity else P.generated.TRAJECTORY_POINTS
        if len(times) != len(pressures) or not 1 <= len(times) <= n_max:
            raise SoftgripError(f"a trajectory needs 1..{n_max} points with a pressure for each time")
        if np.any(np.diff(times) <= 0) or times[0] < 0:
            raise SoftgripError("trajectory times must start at or after 0 and increase")
        wire = self._wire_channel(ch)
        self.command("TRAJECTORY_CLEAR", channel=wire)
        for i, (t, p) in enumerate(zip(times, pressures)):
            self.command("TRAJECTORY_POINT", channel=wire, index=i, time=t, pressure=round(p))

    def start_trajectory(self, channels, loops: int = 1) -> None:
        mask = 0
        for ch in ([channels] if isinstance(channels, int) else channels):
            mask |= 1 << self._wire_channel(ch)
        self.command("TRAJECTORY_START", mask=mask, loops=loops)

    # ------------------------------------------------------------------ board
    def estop(self) -> None:
        self.command("ESTOP")

    def clear_faults(self) -> None:
        self.command("CLEAR_FAULTS")

    def set_telemetry_rate(self, hz: float) -> None:
        self.command("SET_TELEMETRY", rate=int(round(hz)))

    def start_session(self, heartbeat_period: float | None = None) -> None:
        """Opens a session (arms the board's link watchdog) and keeps it fed from a heartbeat thread."""
        if heartbeat_period is None:
            heartbeat_period = max(0.02, self.get_setting("link_timeout") / 5.0)
        self.command("SESSION", open=1)
        self._session.set()
        if self._heartbeat is None or not self._heartbeat.is_alive():
            self._heartbeat = threading.Thread(target=self._beat, args=(heartbeat_period,),
                                               name="softgrip-heartbeat", daemon=True)
            self._heartbeat.start()

    def end_session(self) -> None:
        self._session.clear()
        self.command("SESSION", open=0)

    def _beat(self, period: float) -> None:
        while self._session.is_set() and not self._closing.wait(period):
            if not self._session.is_set():
                return
            try:
                self._send("HEARTBEAT")
            except SoftgripError:
                return

    # ------------------------------------------------------------------ settings
    @staticmethod
    def _setting(name: str) -> P.generated.SettingSpec:
        spec = P.SETTINGS.get(name)
        if spec is None:
            raise SoftgripError(f"unknown setting {name!r}; see `softgrip config get`")
        return spec

    def _setting_channel(self, spec, ch) -> int:
        if not spec.per_channel:
            if ch not in (None, "all"):
                raise SoftgripError(f"{spec.name} is a global setting; give no channel")
            return P.CHANNEL_ALL
        if ch in (None, "all"):
            raise SoftgripError(f"{spec.name} is set per channel; give a channel 1..{self.channels}")
        return self._wire_channel(ch)

    def get_setting(self, name: str, ch=None) -> float:
        spec = self._setting(name)
        got = self.command("GET_SETTING", reply="SETTING", setting=spec.id, channel=self._setting_channel(spec, ch))
        return float(got["value"])

    def set_setting(self, name: str, value: float, ch=None) -> None:
        spec = self._setting(name)
        if not spec.min <= value <= spec.max:
            raise SoftgripError(f"{name} = {value:g} {spec.unit} is outside {spec.min:g}..{spec.max:g}")
        self.command("SET_SETTING", setting=spec.id, channel=self._setting_channel(spec, ch), value=value)

    def settings(self) -> dict[str, float | list[float]]:
        """Every setting: global ones as floats, per-channel ones as lists (channel 1 first)."""
        out = {}
        for name, spec in P.SETTINGS.items():
            if spec.per_channel:
                out[name] = [self.get_setting(name, ch) for ch in range(1, self.channels + 1)]
            else:
                out[name] = self.get_setting(name)
        return out

    def save_settings(self) -> None:
        self.command("SAVE_SETTINGS")

    def reset_settings(self) -> None:
        self.command("RESET_SETTINGS")

    def status(self) -> Status:
        got = self.command("GET_STATUS", reply="STATUS")
        counters = {k: got[k] for k in ("rx_frames", "rx_crc_errors", "rx_cobs_errors", "rx_length_errors",
                                        "rx_unknown", "rx_refused", "rx_overflows", "tx_dropped")}
        return Status(faults=got["faults"], channel_faults=[int(x) for x in got["fault"]], counters=counters,
                      uptime=got["uptime"], tick_max=got["tick_max"], reset_cause=got["reset_cause"])

    # ------------------------------------------------------------------ telemetry
    def read_telemetry(self, timeout: float = 1.0) -> Telemetry | None:
        """Next telemetry frame in order, or None after timeout; raises DeviceLost once the link is gone."""
        try:
            t = self.telemetry.get(timeout=timeout)
        except queue.Empty:
            self._raise_if_lost()
            return None
        if t is None:
            self._raise_if_lost()
        return t

    def drain_telemetry(self) -> list[Telemetry]:
        """Every telemetry frame received and not yet read."""
        out = []
        while True:
            try:
                t = self.telemetry.get_nowait()
            except queue.Empty:
                return out
            if t is not None:
                out.append(t)

    def subscribe(self, callback: Callable[[Telemetry], None]) -> None:
        self._subscribers.append(callback)
