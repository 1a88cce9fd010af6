"""Results cache of FE analyses, one JSON file per analysis, keyed by the hash of everything that decides
the result: the geometry, the law, the mesh size, the bulk-modulus ratio, the pressure and options, and the
FE code itself (a hash of the sources that compute a result), so an interrupted study resumes and a code change
invalidates what it would change."""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ...material.laws import law_to_dict

_HERE = Path(__file__).resolve().parent


_NUMERICS = ("mesh.py", "material.py", "solver.py", "analysis.py")   # the files that decide a result


def code_version() -> str:
    h = hashlib.sha256()
    for f in sorted(_HERE / n for n in _NUMERICS):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def default_dir() -> Path:
    return Path(os.environ.get("SOFTGRIP_FEA_CACHE", Path.home() / ".cache" / "softgrip" / "fea"))


def key(geom, law, h: float, kappa_ratio: float, pressure: float, options: dict) -> str:
    spec = {"geometry": geom.as_dict(), "law": law_to_dict(law), "h": h, "kappa_ratio": kappa_ratio,
            "pressure": pressure, "options": options, "code": code_version()}
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:24]


class Cache:
    def __init__(self, directory=None):
        self.dir = Path(directory) if directory else default_dir()

    def get(self, k: str):
        f = self.dir / f"{k}.json"
        if not f.is_file():
            return None
        try:
            return json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            return None

    def put(self, k: str, value: dict) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        tmp = self.dir / f".{k}.{os.getpid()}.tmp"
        tmp.write_text(json.dumps(value))
        tmp.replace(self.dir / f"{k}.json")
