"""Everything `softgrip design mould` writes, made in memory first so a failure leaves no file behind."""
from __future__ import annotations

from pathlib import Path

from .export import stl_bytes, threemf_bytes
from .parts import Mould
from .preview import preview_png, section_png
from .shapes import mesh_arrays, topology
from .sheet import casting_sheet


def mould_files(mould: Mould, preview: bool = True) -> dict[str, bytes]:
    """File name -> content of every output of a mould: STL and 3MF per part, preview.png and section.png, casting.md.
    """
    files = {}
    for part in mould.parts.values():
        v, t = mesh_arrays(part.printed())
        top = topology(v, t, count_shells=False)
        if not top.solid:
            raise RuntimeError(f"mould part {part.name} is not a closed, oriented solid: {top}")
        files[f"{part.name}.stl"] = stl_bytes(v, t, part.name)
        files[f"{part.name}.3mf"] = threemf_bytes(v, t, part.name)
    if preview:
        files["preview.png"] = preview_png(mould)
        files["section.png"] = section_png(mould)
    files["casting.md"] = casting_sheet(mould).encode()
    return files


def write_files(files: dict[str, bytes], out_dir: Path) -> list[Path]:
    """Writes the files into out_dir (made if missing); returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, data in files.items():
        path = out_dir / name
        path.write_bytes(data)
        paths.append(path)
    return paths
