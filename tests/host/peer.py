"""A scripted board for host tests: speaks the real protocol on the master side of a real pty.

It is not a model of the firmware: it answers what a test tells it to, so the host's error paths
(nacks, silence, garbage, schema mismatch, unplug) can be driven exactly.
"""
from __future__ import annotations

import os
import pty
import select
import threading
import time
import tty

from softgrip import protocol as P
from softgrip.protocol import encode_frame, encode_payload


class ScriptedBoard:
    def __init__(self, channels: int = 4, schema_hash: int = P.SCHEMA_HASH):
        self.master, slave = pty.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        os.close(slave)
        self.channels = channels
        self.schema_hash = schema_hash
        self.decoder = P.FrameDecoder()
        self.received: list[tuple[str, dict]] = []    # (message name, fields) of every verified command
        self.nack: dict[str, int] = {}                 # message name -> status to answer
        self.silent: dict[str, int] = {}               # message name -> acks to swallow
        self.settings = {(s.id, ch): s.default for s in P.SETTINGS.values() for ch in list(range(channels)) + [0xFF]}
        self.rate = 0.0
        self.announce = True                           # send IDENTIFY when the port is opened (boot)
        self.counter = 0
        self.skip_counters: set[int] = set()          # telemetry counters not sent (gaps)
        self.pressure = [0.0] * channels
        self._tx_seq = 0
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ sending
    def send(self, name: str, **values) -> None:
        self._tx_seq = (self._tx_seq + 1) & 0xFF
        self.write(encode_frame(self._tx_seq, P.MESSAGES[name].id, encode_payload(name, **values)))

    def write(self, data: bytes) -> None:
        with self._lock:
            try:
                os.write(self.master, data)
            except OSError:
                pass

    def identify(self) -> None:
        self.send("IDENTIFY", protocol_version=P.PROTOCOL_VERSION, fw_major=0, fw_minor=1, fw_patch=0,
                  git_hash=0x1234ABCD, schema_hash=self.schema_hash, channels=self.channels, rx_buffer=128,
                  tx_buffer=256, trajectory_points=P.generated.TRAJECTORY_POINTS, reset_cause=1, baud=250000,
                  settings_generation=1)

    def telemetry(self) -> None:
        c = self.counter
        self.counter = (self.counter + 1) & 0xFFFF
        if c in self.skip_counters:
            return
        n = self.channels
        self.send("TELEMETRY", counter=c, time=(time.monotonic() % 4000), flags=1, faults=0, supply=0, rx_errors=0,
                  pressure=self.pressure, setpoint=[0.0] * n, duty=[0.0] * n, mode_fault=[0] * n)

    # ------------------------------------------------------------------ loop
    def _slave_open(self) -> bool:
        # No POLLHUP on the master while some process holds the slave side open.
        p = select.poll()
        p.register(self.master, select.POLLHUP)
        return not any(ev & select.POLLHUP for _, ev in p.poll(0))

    def _loop(self) -> None:
        next_t = time.monotonic()
        was_open = False
        while not self._stop.is_set():
            now_open = self._slave_open()
            if now_open and not was_open and self.announce:
                self.identify()              # like the firmware after the reset a port open causes
            was_open = now_open
            timeout = 0.01 if self.rate <= 0 else max(0.0, next_t - time.monotonic())
            try:
                r, _, _ = select.select([self.master], [], [], timeout)
                data = os.read(self.master, 4096) if r else b""
            except OSError:
                data = b""
                time.sleep(0.01)
            for fr in self.decoder.feed(data):
                self._handle(fr)
            if self.rate > 0 and time.monotonic() >= next_t:
                self.telemetry()
                next_t += 1.0 / self.rate

    def _handle(self, fr) -> None:
        spec = P.MESSAGES_BY_ID.get(fr.msg_id)
        if spec is None:
            return
        name, values = P.decode_payload(fr.msg_id, fr.payload)
        self.received.append((name, values))
        if self.silent.get(name, 0) > 0:
            self.silent[name] -= 1
            return
        status = self.nack.get(name, P.Status.OK)
        if status == P.Status.OK:
            if name == "IDENTIFY_REQUEST":
                self.identify()
            elif name == "SET_TELEMETRY":
                self.rate = values["rate"]
            elif name == "GET_SETTING":
                self.send("SETTING", setting=values["setting"], channel=values["channel"],
                          value=self.settings[(values["setting"], values["channel"])])
            elif name == "SET_SETTING":
                self.settings[(values["setting"], values["channel"])] = values["value"]
            elif name == "GET_STATUS":
                self.send("STATUS", faults=0, rx_frames=len(self.received), rx_crc_errors=0, rx_cobs_errors=0,
                          rx_length_errors=0, rx_unknown=0, rx_refused=0, rx_overflows=0, tx_dropped=0,
                          uptime=1.0, tick_max=1000, reset_cause=1, fault=[0] * self.channels)
        if name != "HEARTBEAT":
            self.send("ACK", ack_seq=fr.seq, ack_id=fr.msg_id, status=int(status))

    def names(self) -> list[str]:
        return [n for n, _ in self.received]

    # Closes the master side: the host sees the board unplugged.
    def unplug(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1)
        os.close(self.master)

    def close(self) -> None:
        if not self._stop.is_set():
            self.unplug()
