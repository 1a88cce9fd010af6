"""The device client: the API of one softgrip board (channels, settings, status, telemetry) over a FrameLink
(reader thread, framing, acks and retries; softgrip.link) and a Session (heartbeat, link watchdog; softgrip.session)."""
from __future__ import annotations

import queue
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import serial

from . import protocol as P
from .errors import SoftgripError
from .link import CommandRefused, DeviceLost, FrameLink
from .frame_queue import BatchQueue
from .protocol.telemetry import Telemetry
from .session import Session
from .transport import DEFAULT_BAUD, open_link, resets_on_open

__all__ = ["Device", "CommandRefused", "DeviceLost", "Identity", "Status", "Telemetry"]


@dataclass
class Identity:
    """What the board reports about itself (IDENTIFY): versions, hashes, channel count, buffer sizes (bytes), trajectory
    capacity, reset cause, baud (bit/s).
    """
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

    def reset_causes(self) -> list[str]:
        """Names of the MCUSR bits set in reset_cause."""
        return [c.name for c in P.ResetCause if self.reset_cause >> c.value & 1]


@dataclass
class Status:
    """The board's status (GET_STATUS): fault bits, per-channel fault bits, link counters, uptime (s), worst tick
    (tick_max, CPU cycles), reset cause.
    """
    faults: int
    channel_faults: list[int]
    counters: dict
    uptime: float
    tick_max: int
    reset_cause: int

    def fault_names(self) -> list[str]:
        """Names of the global fault bits set."""
        return fault_names(self.faults)


# Fault bits that only inform (they never latch the controller); plots and verdicts leave them out.
INFORMATIONAL_FAULTS = (1 << P.Fault.SETTINGS_DEFAULTED) | (1 << P.Fault.WATCHDOG_RESET)


def fault_names(faults: int) -> list[str]:
    """Names of the global fault bits set in a fault word."""
    return [f.name for f in P.Fault if faults >> f.value & 1]


def channel_fault_names(bits: int) -> list[str]:
    """Names of the channel fault bits set in a channel fault byte."""
    return [f.name for f in P.ChannelFault if bits >> f.value & 1]


class Device:
    """A softgrip board on a serial link. Use Device.open(...) as a context manager."""

    def __init__(self, link: serial.SerialBase, port: str = "", ack_timeout: float = 0.25, retries: int = 3):
        self.port = port
        self.identity: Identity | None = None
        self.frames = FrameLink(link, port, ack_timeout, retries)
        self.session = Session(self.frames)

    @property
    def link(self) -> serial.SerialBase:
        """The pyserial object under the link (raw writes in tests)."""
        return self.frames.serial

    @property
    def ack_timeout(self) -> float:
        """Seconds a command waits for its ack before it is sent again."""
        return self.frames.ack_timeout

    @ack_timeout.setter
    def ack_timeout(self, seconds: float) -> None:
        self.frames.ack_timeout = seconds

    @property
    def retries(self) -> int:
        """Times a command is sent again after silence."""
        return self.frames.retries

    @retries.setter
    def retries(self, n: int) -> None:
        self.frames.retries = n

    @property
    def decoder(self) -> P.FrameDecoder:
        """The link's frame decoder (its error counters)."""
        return self.frames.decoder

    @property
    def telemetry(self) -> BatchQueue:
        """The queue of received Telemetry frames (queue.Queue's get/get_nowait/qsize, and drain)."""
        return self.frames.telemetry

    @property
    def gaps(self) -> int:
        """Telemetry frames missing so far (counter jumps)."""
        return self.frames.gaps

    @property
    def decode_errors(self) -> int:
        """Verified frames whose payload did not fit their message."""
        return self.frames.decode_errors

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(cls, port: str, baud: int | None = None, timeout: float | None = None, boot_wait: float | None = None,
             resend: float | None = None, check_schema: bool = True) -> "Device":
        """Opens the link, waits for IDENTIFY across the board's auto-reset, checks the schema hash (times in s).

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
        reply = self.frames.wait_reply(ident, min(boot_wait, timeout))
        next_send = time.monotonic()
        while reply is None and time.monotonic() < deadline:
            if time.monotonic() >= next_send:
                self.frames.send("IDENTIFY_REQUEST")
                next_send = time.monotonic() + resend
            reply = self.frames.wait_reply(ident, min(0.05, max(0.0, deadline - time.monotonic())))
        if reply is None:
            self.frames.raise_if_lost()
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
        """Number of channels the board reported (0 before identification)."""
        return self.identity.channels if self.identity else 0

    def close(self) -> None:
        """Ends the session (channels keep their state; the board's link watchdog is disarmed) and closes the link."""
        if self.frames.closing.is_set():
            return
        if self.session.is_open and self.frames.error is None:
            try:
                self.session.close()
            except SoftgripError:
                pass
        self.frames.close()

    def reconnect(self, timeout: float | None = None) -> "Device":
        """Resubscribes after a DeviceLost by opening the same port again within timeout (s); returns the new Device."""
        self.close()
        return Device.open(self.port, self.link.baudrate, timeout)

    def command(self, name: str, reply: str | None = None, **values) -> dict | None:
        """Sends a command and waits for its ack, retrying on silence; raises CommandRefused on a nack."""
        return self.frames.command(name, reply, **values)

    # ------------------------------------------------------------------ channels
    def _wire_channel(self, ch: int | str | None) -> int:
        if ch is None or ch == "all":
            return P.CHANNEL_ALL
        ch = int(ch)
        if not 1 <= ch <= max(self.channels, 1):
            raise SoftgripError(f"channel {ch} does not exist (the board has channels 1..{self.channels})")
        return ch - 1

    def set_pressure(self, ch, pa: float) -> None:
        """Sets channel ch's (1-based, None or "all" = every channel) pressure setpoint, pa in Pa gauge (rounded to 1
        Pa).
        """
        self.command("SET_PRESSURE", channel=self._wire_channel(ch), pressure=round(pa))

    def set_duty(self, ch, fraction: float) -> None:
        """Sets channel ch's open-loop valve duty, fraction 0..1 (switches the channel to DUTY mode)."""
        if not 0.0 <= fraction <= 1.0:
            raise SoftgripError(f"duty {fraction * 100:g} % is outside 0..100 %")
        self.command("SET_DUTY", channel=self._wire_channel(ch), duty=fraction)

    def vent(self, ch=None) -> None:
        """Switches channel ch (None = every channel) to VENT mode."""
        self.command("SET_MODE", channel=self._wire_channel(ch), mode=P.Mode.VENT)

    def set_mode(self, ch, mode: P.Mode) -> None:
        """Sets channel ch's control mode (softgrip.protocol Mode)."""
        self.command("SET_MODE", channel=self._wire_channel(ch), mode=int(mode))

    def set_bangbang(self, ch, setpoint_pa: float, band_pa: float) -> None:
        """Sets channel ch to bang-bang control around setpoint_pa (Pa gauge) with a band of band_pa (Pa)."""
        self.command("SET_BANGBANG", channel=self._wire_channel(ch), setpoint=round(setpoint_pa), band=round(band_pa))

    def load_trajectory(self, ch, times_s, pressures_pa) -> None:
        """Loads channel ch's pressure profile: times_s (s since start, increasing from >= 0) and pressures_pa (Pa
        gauge), replacing the previous one.
        """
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
        """Starts the loaded profiles of the given channel(s) (1-based) together, repeated loops times (0 = forever)."""
        mask = 0
        for ch in ([channels] if isinstance(channels, int) else channels):
            mask |= 1 << self._wire_channel(ch)
        self.command("TRAJECTORY_START", mask=mask, loops=loops)

    # ------------------------------------------------------------------ board
    def estop(self) -> None:
        """Latches the e-stop: the board vents every channel and stops the pump; only clear_faults releases it."""
        self.command("ESTOP")

    def clear_faults(self) -> None:
        """Clears the board's latched faults."""
        self.command("CLEAR_FAULTS")

    def set_telemetry_rate(self, hz: float) -> None:
        """Sets the telemetry rate, hz in Hz (rounded to an integer; 0 = off, at most 1000)."""
        self.command("SET_TELEMETRY", rate=int(round(hz)))

    def start_session(self, heartbeat_period: float | None = None) -> None:
        """Opens a session (arms the board's link watchdog) and keeps it fed every heartbeat_period s
        (default: a fifth of the board's link_timeout)."""
        if heartbeat_period is None:
            heartbeat_period = max(0.02, self.get_setting("link_timeout") / 5.0)
        self.session.open(heartbeat_period)

    def end_session(self) -> None:
        """Closes the session: the board's link watchdog is disarmed, the channels keep their state."""
        self.session.close()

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
        """Reads a setting by name (channel ch for per-channel settings), in its SI unit."""
        spec = self._setting(name)
        got = self.command("GET_SETTING", reply="SETTING", setting=spec.id, channel=self._setting_channel(spec, ch))
        return float(got["value"])

    def set_setting(self, name: str, value: float, ch=None) -> None:
        """Writes a setting by name (channel ch for per-channel settings), value in its SI unit, range-checked against
        the schema.
        """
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
        """Saves the board's settings to EEPROM."""
        self.command("SAVE_SETTINGS")

    def reset_settings(self) -> None:
        """Loads the default settings into the board's RAM (save_settings persists them)."""
        self.command("RESET_SETTINGS")

    def status(self) -> Status:
        """Reads the board's Status."""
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
            self.frames.raise_if_lost()
            return None
        if t is None:
            self.frames.raise_if_lost()
        return t

    def drain_telemetry(self) -> list[Telemetry]:
        """Every telemetry frame received and not yet read."""
        return [t for t in self.telemetry.drain() if t is not None]

    def subscribe(self, callback: Callable[[Telemetry], None]) -> None:
        """Calls callback(telemetry) from the reader thread for every telemetry frame."""
        self.frames.subscribe(callback)
