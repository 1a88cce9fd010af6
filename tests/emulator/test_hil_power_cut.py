"""HIL, settings across a power cut: the real firmware in simavr is cut off at every byte of a save (and with the
byte being written torn), then boots from that EEPROM image: it loads the old or the new settings, never the
defaults, and IDENTIFY says which generation."""
from __future__ import annotations

import pytest

from hil import require_backend

from softgrip import protocol as P
from softgrip.emulator.backends import ELF
from softgrip.emulator.lockstep import F_CPU, Harness

PORF = 0x01
SLOT_BYTES = 1024          # firmware/src/core/settings.h: slot k at k * SLOT_BYTES
REGION = 2 * SLOT_BYTES
# (setting, channel or None for a global one, value of the old image, value of the new one)
CHANGES = [("kp", 0, 3.0e-5, 4.5e-5), ("kp", 3, 3.5e-5, 5.5e-5), ("ki", 1, 3.0e-4, 1.5e-4),
           ("cal_offset", 2, -1200.0, 800.0), ("link_timeout", None, 1.25, 0.75), ("pwm_hz", None, 25.0, 40.0)]


class Board:
    """The firmware in the simavr harness, spoken to with raw frames (no plant, no pty: fast boots)."""

    def __init__(self):
        self.h = Harness([str(ELF.parent.parent / "emulator" / "softgrip-avr-harness"), str(ELF)])
        self.h.set_vref(5.0)
        self.h.set_analogs([(i, 0.2) for i in range(4)])
        self.dec = P.FrameDecoder()
        self.seq = 0

    # Sends one command frame.
    def send(self, name: str, **values) -> None:
        self.seq = self.seq % 250 + 1
        self.h.uart_in(P.encode_frame(self.seq, P.MESSAGES[name].id, P.encode_payload(name, **values)))

    # Sends one command and runs until its ACK (one at a time, as the host does); returns the frames received.
    def command(self, name: str, **values) -> list[tuple[str, dict]]:
        self.send(name, **values)
        frames: list[tuple[str, dict]] = []
        for _ in range(100):
            frames += self.run(0.001)
            if any(n == "ACK" and f["ack_seq"] == self.seq for n, f in frames):
                assert all(f["status"] == 0 for n, f in frames if n == "ACK"), frames
                return frames
        raise AssertionError(f"{name} was not acknowledged within 0.1 s: {frames}")

    # Runs for `seconds` of emulated time; returns the decoded frames the firmware sent, as (name, fields).
    def run(self, seconds: float) -> list[tuple[str, dict]]:
        step = self.h.advance(int(seconds * F_CPU))
        return [P.decode_payload(f.msg_id, f.payload) for f in self.dec.feed(bytes(step.uart))]

    # Power-on reset on the given EEPROM region; returns (settings_generation, {(setting, ch): value}).
    def boot(self, image: bytes) -> tuple[int, dict]:
        self.h.eeprom_write(0, image)
        self.h.reset(PORF)
        self.dec = P.FrameDecoder()
        start = self.h.cycle
        frames: list[tuple[str, dict]] = []
        while not any(n == "IDENTIFY" for n, _ in frames):   # the boot announcement: the UART is up
            assert self.h.cycle - start < F_CPU // 5, "no boot announcement within 0.2 s"
            frames += self.run(0.001)
        for name, ch, _, _ in CHANGES:
            frames += self.command("GET_SETTING", setting=P.SETTINGS[name].id,
                                   channel=P.CHANNEL_ALL if ch is None else ch)
        ident = [f for n, f in frames if n == "IDENTIFY"]
        got = {(f["setting"], f["channel"]): f["value"] for n, f in frames if n == "SETTING"}
        assert len(ident) == 1 and len(got) == len(CHANGES), frames
        return ident[0]["settings_generation"], got

    # Sets the settings of one column of CHANGES and saves them, recording the EEPROM after every tick.
    def save(self, column: int) -> list[bytes]:
        for name, ch, *values in CHANGES:
            self.command("SET_SETTING", setting=P.SETTINGS[name].id, channel=P.CHANNEL_ALL if ch is None else ch,
                         value=values[column])
        self.send("SAVE_SETTINGS")
        images = [self.h.eeprom_read(0, REGION)]
        for _ in range(3000):
            frames = self.run(0.001)
            image = self.h.eeprom_read(0, REGION)
            if image != images[-1]:
                images.append(image)
            if any(n == "ACK" and f["ack_id"] == P.MESSAGES["SAVE_SETTINGS"].id for n, f in frames):
                assert all(f["status"] == 0 for n, f in frames if n == "ACK"), frames
                return images
        raise AssertionError("SAVE_SETTINGS was not acknowledged within 3 s")

    def close(self) -> None:
        self.h.close()


# True when the settings read back are column `column` of CHANGES.
def matches(got: dict, column: int) -> bool:
    return all(got[(P.SETTINGS[name].id, P.CHANNEL_ALL if ch is None else ch)] == pytest.approx(values[column], rel=1e-6)
               for name, ch, *values in CHANGES)


def test_a_power_cut_at_any_byte_of_a_save_boots_the_old_or_the_new_settings():
    require_backend("avr")
    board = Board()
    try:
        board.run(0.05)
        board.save(0)                              # the old settings: generation 1 in slot 1
        # the new settings into the blank slot 0 (a whole image), then the old column again into slot 1
        # (only the changed bytes): every intermediate EEPROM image of both saves
        cuts = [(images, old_gen) for images, old_gen in ((board.save(1), 1), (board.save(0), 2))]
        checked = 0
        for images, old_gen in cuts:
            old_col, new_col = (0, 1) if old_gen == 1 else (1, 0)
            assert len(images) > 2
            for i, image in enumerate(images):
                torn = []
                if i + 1 < len(images):             # the next byte being written when the power went: any value
                    nxt = images[i + 1]
                    at = next(k for k in range(REGION) if nxt[k] != image[k])
                    torn = [image[:at] + bytes([nxt[at] ^ 0xFF]) + image[at + 1:]]
                for cut in [image] + torn:
                    gen, got = board.boot(cut)
                    if i == len(images) - 1 and cut is image:
                        assert gen == old_gen + 1 and matches(got, new_col), (i, gen, got)
                    else:
                        assert gen == old_gen and matches(got, old_col), (i, gen, got)
                    checked += 1
        assert checked >= 200
        print(f"{checked} power cuts checked")
    finally:
        board.close()
