"""Checks an installed crownshape wheel. scripts/test_wheels runs it with the python of a bare
virtual environment that holds numpy and the wheel alone, with no cargo, rustc or C++ compiler
on PATH.

  wheel_check.py --backends cgal,rust,auto [--cli BIN FILE ...] [--dump OUT.json FILE ...]

--backends: what crownshape.backends() must say; without "cgal", asking for it must be an
InputError that names the alternative. --cli: each FILE's crown from the wheel (default
options) equals the command line's (vertices, faces, alpha, volume, the PLY's bytes). --dump:
each FILE's crown as digests and scalars in a JSON file, for comparing two wheels.
"""

import argparse
import hashlib
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "tests"))
from plyfile_lite import read_ply  # noqa: E402

import crownshape  # noqa: E402

TOOLCHAIN = ["cargo", "rustc", "rustup", "maturin", "c++", "g++", "gcc", "cc", "clang"]


def check_environment() -> None:
    found = {t: shutil.which(t) for t in TOOLCHAIN if shutil.which(t)}
    assert not found, f"a toolchain is on PATH: {found}"
    where = Path(crownshape.__file__).resolve()
    assert Path(sys.prefix).resolve() in where.parents, (
        f"crownshape was imported from {where}, not from the environment {sys.prefix}"
    )
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, crownshape "
          f"{crownshape.__version__} from {where.parent}, backends {crownshape.backends()}")


def check_backends(expected: str) -> None:
    have = crownshape.backends()
    assert have == tuple(expected.split(",")), (have, expected)
    if "cgal" in have:
        return
    cube = np.array([[i & 1, (i >> 1) & 1, i >> 2] for i in range(8)], dtype=np.float64)
    try:
        crownshape.reconstruct(cube, backend="cgal")
    except crownshape.InputError as e:
        message = str(e)
        assert "backend='rust'" in message and "cgal" in message, message
        print(f"backend='cgal' refused: {message}")
    else:
        raise AssertionError("backend='cgal' was accepted by a build without CGAL")


def check_against_cli(cli: str, files: list) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name in files:
            path = Path(name)
            start = time.perf_counter()
            crown = crownshape.reconstruct(crownshape.read_points(path))
            seconds = time.perf_counter() - start
            mesh, report = Path(tmp) / "cli.ply", Path(tmp) / "cli.json"
            subprocess.run(
                [cli, "reconstruct", str(path), "-o", str(mesh), "--report", str(report), "-q"],
                check=True,
            )
            vertices, faces = read_ply(mesh)
            theirs = json.loads(report.read_text())
            np.testing.assert_array_equal(crown.vertices, vertices)
            np.testing.assert_array_equal(crown.faces, faces)
            assert crown.alpha == theirs["alpha"], (crown.alpha, theirs["alpha"])
            assert crown.volume == theirs["volume"], (crown.volume, theirs["volume"])
            mine = Path(tmp) / "wheel.ply"
            crown.write(mine)
            assert mine.read_bytes() == mesh.read_bytes(), f"{path.name}: the PLY files differ"
            print(f"{path.name}: equal to the command line: {len(crown.vertices)} vertices, "
                  f"{len(crown.faces)} faces, alpha {crown.alpha!r}, volume {crown.volume!r} "
                  f"({seconds:.2f} s in the wheel)")


def digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def dump(out: str, files: list) -> None:
    crowns = {}
    for name in files:
        path = Path(name)
        try:
            crown = crownshape.reconstruct(crownshape.read_points(path))
            crowns[path.name] = {
                "vertices": len(crown.vertices),
                "faces": len(crown.faces),
                "vertices_sha256": digest(crown.vertices),
                "faces_sha256": digest(crown.faces),
                "alpha": crown.alpha,
                "volume": crown.volume,
                "valid": crown.valid,
            }
        except (crownshape.InputError, crownshape.NoValidAlpha, crownshape.LimitError) as e:
            crowns[path.name] = {"error": type(e).__name__, "message": str(e)}
        print(f"{path.name}: {crowns[path.name].get('faces', crowns[path.name].get('error'))}")
    Path(out).write_text(json.dumps(crowns, indent=1, sort_keys=True) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backends", required=True)
    parser.add_argument("--cli", nargs="+", metavar=("BIN", "FILE"))
    parser.add_argument("--dump", nargs="+", metavar=("OUT", "FILE"))
    args = parser.parse_args()
    check_environment()
    check_backends(args.backends)
    if args.cli:
        check_against_cli(args.cli[0], args.cli[1:])
    if args.dump:
        dump(args.dump[0], args.dump[1:])


if __name__ == "__main__":
    main()
