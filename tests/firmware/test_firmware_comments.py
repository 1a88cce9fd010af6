"""Firmware comments: a `//` comment line above every function defined in firmware/ (the firmware, its tests and
tools, Klipper-like), and no comment narrating the code's history (sessions, rounds of work, "changed in")."""
from __future__ import annotations

import re

from tooling import ROOT

FIRMWARE = ROOT / "firmware"
# A line that is a statement or a declaration of something other than a function.
NOT_DEF = re.compile(r"^\s*(if|for|while|switch|return|else|case|do|ATOMIC_BLOCK|namespace|struct|class|enum|union|"
                     r"using|typedef|#|//|\}|\{)\b")
# A function definition's first line (indented at most one level, a body opening on it).
DEF = re.compile(r"^(\s{0,2})(?:(?:static|inline|constexpr|extern|\[\[noreturn\]\]|__attribute__\(\([^)]*\)\))\s+)*"
                 r"(?:(?:const|unsigned|signed|volatile)\s+)*[A-Za-z_][\w:<>]*[\s*&]+[*&]?(?:[A-Za-z_][\w:]*::)?~?"
                 r"[A-Za-z_]\w*\s*\([^;{]*\)\s*(?:const\s*)?\{")
HISTORY = re.compile(r"\bsession \d|\bround(s)? of work|\bchanged in\b|\bthis session\b|\bsession 2\b", re.I)


# C and C++ sources under firmware/ (the generated header excluded).
def sources():
    return [p for p in sorted(FIRMWARE.rglob("*")) if p.suffix in (".cpp", ".h", ".c") and "generated" not in p.parts]


# Function definitions in text with no `//` line above them (attribute and template lines skipped): line numbers.
def uncommented(text: str) -> list[int]:
    lines = text.splitlines()
    out = []
    for i, line in enumerate(lines):
        is_def = DEF.match(line) or re.match(r"^ISR\(", line)
        if NOT_DEF.match(line) or "=" in line.split("(")[0] or not is_def:
            continue
        j = i - 1
        while j >= 0 and lines[j].strip().startswith(("__attribute__", "template")):
            j -= 1
        if j < 0 or not lines[j].strip().startswith("//"):
            out.append(i + 1)
    return out


def test_every_firmware_function_has_a_comment_line():
    missing = [f"{p.relative_to(ROOT)}:{n}" for p in sources() for n in uncommented(p.read_text())]
    assert not missing, "functions without a // comment above them:\n" + "\n".join(missing)


def test_the_comment_check_sees_a_bare_function():
    assert uncommented("// Adds.\nint add(int a) { return a; }\nint bare(int b) {\n  return b;\n}\n") == [3]


def test_no_firmware_comment_narrates_history():
    found = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in sources() for m in HISTORY.finditer(p.read_text())]
    assert not found, found
