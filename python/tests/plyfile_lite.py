"""The vertices and faces of a mesh crownshape wrote, with numpy alone: imported by the pytest
suite (through conftest) and by scripts/wheel_check.py, which runs in a bare environment
holding only numpy and an installed wheel."""

from pathlib import Path

import numpy as np


def read_ply(path: Path):
    """The vertices and faces of a binary little-endian PLY as crownshape writes it (double
    x, y, z; a uchar-counted list of int corners per face; maybe a double alpha per face)."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header, header
    counts = {l.split()[1]: int(l.split()[2]) for l in header if l.startswith("element")}
    face_props = header[[i for i, l in enumerate(header) if l.startswith("element face")][0] + 1 :]
    has_alpha = any(l.startswith("property double alpha") for l in face_props)
    nv, nf = counts["vertex"], counts["face"]
    vertices = np.frombuffer(data, dtype="<f8", count=3 * nv, offset=end).reshape(nv, 3)
    face = [("n", "u1"), ("corners", "<i4", 3)] + ([("alpha", "<f8")] if has_alpha else [])
    faces = np.frombuffer(data, dtype=np.dtype(face), count=nf, offset=end + 24 * nv)
    assert (faces["n"] == 3).all()
    return vertices, faces["corners"].astype(np.uint32)
