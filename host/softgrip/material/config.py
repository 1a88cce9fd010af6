"""Writing a fitted material into the plant's TOML config: the [material] table in law_to_dict form (SI, Pa).

A new file gets just the table (PlantConfig fills everything else with the paper's rig); an existing config
keeps all its other tables and only its [material] table is replaced.
"""
from __future__ import annotations

import re
import tomllib
from pathlib import Path

from ..errors import SoftgripError
from .laws import law_from_dict, law_to_dict

_TABLE = re.compile(r"^\s*\[\s*([^\]]+?)\s*\]\s*(#.*)?$")


# A TOML value for a float, an int or a list of floats (full precision).
def _toml_value(v) -> str:
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(float(v))


def material_table(law, comments: list[str] = ()) -> str:
    """The [material] table's text for a law (parameters in Pa), with comment lines above it."""
    lines = [f"# {c}" for c in comments] + ["[material]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in law_to_dict(law).items()]
    return "\n".join(lines) + "\n"


def write_material(path: str | Path, law, comments: list[str] = ()):
    """Writes (or replaces) the [material] table of a TOML config file; returns the law read back from it."""
    path = Path(path)
    table = material_table(law, comments)
    if path.exists():
        try:
            old = path.read_text()
            tomllib.loads(old)
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise SoftgripError(f"{path}: cannot update, not a readable TOML file ({exc})") from None
        text = _replace_table(old, table, path)
    else:
        text = table
    try:
        back = law_from_dict(tomllib.loads(text)["material"])
    except (tomllib.TOMLDecodeError, ValueError, KeyError) as exc:
        raise SoftgripError(f"{path}: the written material does not read back ({exc})") from None
    try:
        path.write_text(text)
    except OSError as exc:
        raise SoftgripError(f"cannot write {path}: {exc}") from None
    return back


# Replaces the [material] table in TOML text (or appends one); refuses [material.x] sub-tables.
def _replace_table(text: str, table: str, path: Path) -> str:
    lines = text.splitlines()
    headers = [(i, m.group(1)) for i, ln in enumerate(lines) if (m := _TABLE.match(ln))]
    if any(name.startswith("material.") for _, name in headers):
        raise SoftgripError(f"{path}: has [material.*] sub-tables; edit its material by hand")
    start = next((i for i, name in headers if name == "material"), None)
    if start is None:
        return text.rstrip("\n") + ("\n\n" if text.strip() else "") + table
    end = next((i for i, _ in headers if i > start), len(lines))
    while start > 0 and lines[start - 1].lstrip().startswith("#"):
        start -= 1            # the old table's comment lines go with it
    kept_tail = lines[end:]
    body = lines[:start] + table.rstrip("\n").splitlines() + ([""] if kept_tail else []) + kept_tail
    return "\n".join(body) + "\n"
