"""Mesh files of the parts, in millimetres: binary STL and 3MF (core specification, written with zipfile)."""
from __future__ import annotations

import io
import struct
import zipfile

import numpy as np

from .shapes import merge_soup

SCALE = 1000.0  # m -> mm, the unit slicers expect


def stl_bytes(vertices: np.ndarray, triangles: np.ndarray, name: str) -> bytes:
    """Binary STL (mm) of a solid given as vertices (m) and triangles."""
    v = np.asarray(vertices, dtype=float) * SCALE
    tri = v[np.asarray(triangles)]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    records = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    records["n"], records["v"] = normals, tri
    header = f"softgrip mould part {name} (mm)".encode()[:80].ljust(80, b" ")
    return header + struct.pack("<I", len(tri)) + records.tobytes()


def read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (mm) and triangles read back from binary STL bytes, corners merged."""
    (count,) = struct.unpack_from("<I", data, 80)
    records = np.frombuffer(data, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")], count=count,
                            offset=84)
    return merge_soup(records["v"].astype(float))


_CONTENT_TYPES = """<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
</Types>"""
_RELS = """<?xml version="1.0" encoding="UTF-8"?>
<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">
<Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>
</Relationships>"""
_NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"


def threemf_bytes(vertices: np.ndarray, triangles: np.ndarray, name: str) -> bytes:
    """A 3MF package (mm) holding one object: the solid given as vertices (m) and triangles."""
    v = np.asarray(vertices, dtype=float) * SCALE
    verts = "".join(f'<vertex x="{x:.6f}" y="{y:.6f}" z="{z:.6f}"/>' for x, y, z in v)
    tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in np.asarray(triangles))
    model = (f'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" xmlns="{_NS}">'
             f'<metadata name="Title">{name}</metadata><metadata name="Application">softgrip</metadata>'
             f'<resources><object id="1" type="model" name="{name}"><mesh><vertices>{verts}</vertices>'
             f'<triangles>{tris}</triangles></mesh></object></resources><build><item objectid="1"/></build></model>')
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("[Content_Types].xml", _CONTENT_TYPES)
        z.writestr("_rels/.rels", _RELS)
        z.writestr("3D/3dmodel.model", model)
    return buf.getvalue()


def read_3mf(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (mm) and triangles of the first object of a 3MF package."""
    import xml.etree.ElementTree as ET
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        root = ET.fromstring(z.read("3D/3dmodel.model"))
    ns = {"m": _NS}
    mesh = root.find("m:resources/m:object/m:mesh", ns)
    v = np.array([[float(e.get(k)) for k in "xyz"] for e in mesh.find("m:vertices", ns)])
    t = np.array([[int(e.get(k)) for k in ("v1", "v2", "v3")] for e in mesh.find("m:triangles", ns)])
    return v, t
