"""Setting defaults have one source, protocol/softgrip.toml: the firmware's flash table (SETTING_TABLE in the
generated protocol.h) and the host's softgrip.protocol.generated.SETTING_DEFAULTS are generated from it. These
tests fail when firmware code defines a default again (a distinctive default's value written as a literal, or a
literal stored into a setting) or when the generated table disagrees with the schema."""
from __future__ import annotations

import re
import tomllib

from tooling import ROOT

from softgrip.protocol import generated

SCHEMA = ROOT / "protocol" / "softgrip.toml"
FIRMWARE_SRC = ROOT / "firmware" / "src"
# A literal with one of these values is as likely a count or a rounding constant as a default: not judged.
COMMON = {0.0, 1.0, 2.0, 0.5}
NUMBER = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][-+]?\d+)?|\d*\.\d+(?:[eE][-+]?\d+)?|\d+[eE][-+]?\d+|\d+)[fFuUlL]*(?![\w.])")


# The schema's settings: name -> entry.
def schema_settings() -> dict[str, dict]:
    with open(SCHEMA, "rb") as f:
        return {k: v for k, v in tomllib.load(f)["settings"].items() if isinstance(v, dict)}


# Firmware source files (generated code excluded) with their comments removed: (path, code).
def firmware_code():
    for src in sorted(FIRMWARE_SRC.rglob("*")):
        if src.suffix in (".cpp", ".h") and "generated" not in src.relative_to(FIRMWARE_SRC).parts:
            yield src, re.sub(r"//[^\n]*|/\*.*?\*/", "", src.read_text(), flags=re.S)


def test_host_defaults_table_is_the_schema():
    settings = schema_settings()
    assert generated.SETTING_DEFAULTS == {k: float(v["default"]) for k, v in settings.items()}
    assert generated.PER_CHANNEL_SETTINGS == {k for k, v in settings.items() if v["per_channel"]}
    assert all(generated.SETTINGS[k].default == d for k, d in generated.SETTING_DEFAULTS.items())


# The schema's defaults whose value a literal would only have as a copy: value -> setting names.
def distinctive_defaults() -> dict[float, list[str]]:
    out: dict[float, list[str]] = {}
    for name, entry in schema_settings().items():
        d = float(entry["default"])
        if d not in COMMON and not (d.is_integer() and d < 100):
            out.setdefault(d, []).append(name)
    return out


# The copies of a default in C++ code: (line, what) for a distinctive default's value written as a literal and for
# a literal stored into a setting.
def copies_in(code: str, distinctive: dict[float, list[str]]) -> list[tuple[int, str]]:
    found = []
    for m in NUMBER.finditer(code):
        names = distinctive.get(float(m.group(1)))
        if names:
            found.append((code.count("\n", 0, m.start()) + 1, f"{m.group(0)} (default of {', '.join(names)})"))
    for m in re.finditer(r"settings::set\(\s*[^,()]+,\s*[^,()]+,\s*[-+.\d]", code):
        found.append((code.count("\n", 0, m.start()) + 1, f"a literal stored into a setting: {m.group(0)}"))
    return found


def test_no_default_is_written_twice_in_firmware_code():
    distinctive = distinctive_defaults()
    assert len(distinctive) >= 10  # the check has something to look for
    copies = [f"{src.relative_to(ROOT)}:{line}: {what}" for src, code in firmware_code()
              for line, what in copies_in(code, distinctive)]
    assert not copies, "setting defaults come from the schema's generated table:\n" + "\n".join(copies)


def test_the_check_finds_a_copy():
    code = "static const float MIN_PULSE = 0.004f;\nvoid f() { settings::set(Setting::BAND, 0, 5000.0f); }\n"
    found = copies_in(code, distinctive_defaults())
    assert [line for line, _ in found] == [1, 2, 2], found  # the 0.004, the 5000 (band) and the stored literal
