"""The Python API against the command line on the shared scans: the same mesh (vertices and
faces, bit for bit), the same report but for the timings and the input's name, the same
forest table."""

import csv
import json
import math
import os
import pickle
from pathlib import Path

import numpy as np
import pytest

import crownshape
from conftest import REPO, assert_same_table, read_ply

SAMPLE = REPO / "data" / "sample_tree.xyz"


def without_timings(report: dict) -> dict:
    """The report but its input's name, its timings and the local repair's seconds."""
    r = dict(report)
    r.pop("timings")
    r.pop("input")
    if r.get("local"):
        r["local"] = {k: v for k, v in r["local"].items() if not k.endswith("_s")}
    return r


def cli_crown(run_cli, tmp_path: Path, path: Path, *args: str):
    mesh, report = tmp_path / "cli.ply", tmp_path / "cli.json"
    run_cli("reconstruct", path, "-o", mesh, "--report", report, "-q", *args)
    vertices, faces = read_ply(mesh)
    return vertices, faces, json.loads(report.read_text()), mesh


@pytest.mark.parametrize(
    "name, options, args",
    [
        ("rtls_pc_tree_leafon.txt", {}, []),
        ("treegraph_wood38m_leafoff.txt", {"backend": "rust"}, ["--backend", "rust"]),
        ("pytlidar_palm1_leafon.las", {"method": "local"}, ["--method", "local"]),
        ("voxr_treecloud2013_sapling.xyz", {"search": "bisect"}, ["--search", "bisect"]),
        ("adtree_lille_2.xyz", {"alpha": 0.5}, ["--alpha", "0.5"]),
        (
            "archi_tree1_leafoff.las",
            {"crown_base": "auto", "outliers": True},
            ["--crown-base", "auto", "--outliers"],
        ),
    ],
)
def test_reconstruct_equals_the_command_line(scan, run_cli, tmp_path, name, options, args):
    path = scan(name)
    points = crownshape.read_points(path)
    assert points.dtype == np.float64 and points.ndim == 2 and points.shape[1] == 3
    crown = crownshape.reconstruct(points, **options)
    vertices, faces, report, mesh = cli_crown(run_cli, tmp_path, path, *args)
    assert crown.vertices.dtype == np.float64 and crown.faces.dtype == np.uint32
    np.testing.assert_array_equal(crown.vertices, vertices)
    np.testing.assert_array_equal(crown.faces, faces)
    mine = crown.report
    assert without_timings(mine) == without_timings(report)
    assert set(mine["timings"]) == set(report["timings"])
    assert mine["timings"]["triangulate_s"] > 0
    assert report["input"].endswith(name)
    # The scalars are the report's.
    assert crown.alpha == report["alpha"] or crown.method == "local"
    assert crown.volume == report["volume"] and crown.area == report["area"]
    assert crown.valid == report["valid"]
    assert crown.metrics == report["metrics"]
    # Crown.write writes the command line's file.
    out = tmp_path / "py.ply"
    crown.write(out)
    assert out.read_bytes() == mesh.read_bytes()


def test_a_notebook_session_on_the_sample(tmp_path):
    pd = pytest.importorskip("pandas")
    points = crownshape.read_points(SAMPLE)
    crown = crownshape.reconstruct(points)
    assert crown.valid and crown.volume > 0 and crown.area > 0 and crown.genus is not None
    # Outward: the signed volume of the faces is the crown's volume.
    v, f = crown.vertices, crown.faces.astype(np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    signed = np.einsum("ij,ij->i", a - v.mean(0), np.cross(b - a, c - a)).sum() / 6
    assert math.isclose(signed, crown.volume, rel_tol=1e-9)
    # Every vertex is an input point.
    np.testing.assert_array_equal(points[crown.vertex_points], crown.vertices)
    row = pd.DataFrame([crown.metrics])
    assert row.loc[0, "crown_volume"] == crown.volume
    assert "Crown(exact" in repr(crown)
    for ext in ("obj", "off", "ply"):
        crown.write(tmp_path / f"c.{ext}")
        assert (tmp_path / f"c.{ext}").stat().st_size > 0


def test_any_array_like_gives_the_same_crown():
    points = crownshape.read_points(SAMPLE)
    reference = crownshape.reconstruct(points, backend="rust", threads=1)
    fortran = np.asfortranarray(points)
    as_list = points.tolist()
    strided = np.zeros((len(points), 6))
    strided[:, ::2] = points
    for other in (fortran, as_list, strided[:, ::2], points.astype(np.longdouble)):
        crown = crownshape.reconstruct(other, backend="rust", threads=1)
        np.testing.assert_array_equal(crown.vertices, reference.vertices)
        np.testing.assert_array_equal(crown.faces, reference.faces)


def test_the_input_array_is_borrowed_not_copied():
    # A C-contiguous float64 array goes through untouched: the crown's vertex_points index it.
    points = crownshape.read_points(SAMPLE)
    before = points.copy()
    crownshape.reconstruct(points)
    np.testing.assert_array_equal(points, before)
    assert crownshape._points(points) is points
    assert crownshape._points(np.asfortranarray(points)) is not points


def test_to_trimesh_when_installed():
    trimesh = pytest.importorskip("trimesh")
    crown = crownshape.reconstruct(crownshape.read_points(SAMPLE))
    mesh = crown.to_trimesh()
    assert mesh.is_watertight and math.isclose(mesh.volume, crown.volume, rel_tol=1e-9)


def test_forest_equals_the_command_lines_table(scan, run_cli, tmp_path):
    pd = pytest.importorskip("pandas")
    plot = scan("lidr_mixedconifer_als_plot.laz")
    cloud = crownshape.read_cloud(plot)
    assert cloud.attribute == "treeID" and cloud.classes is not None
    assert cloud.tree_ids.shape == (len(cloud.points),)
    meshes = tmp_path / "meshes"
    columns, kept = crownshape.forest(
        cloud.points, cloud.tree_ids, classes=cloud.classes, meshes=meshes, return_meshes=True
    )
    # Exit code 4: some trees failed (too few points), as in the table.
    run_cli("forest", plot, "-o", tmp_path / "cli", "-q", codes=(0, 4))
    mine = pd.DataFrame(columns)
    cli = pd.read_csv(tmp_path / "cli" / "crowns.csv", dtype={"tree_id": str}, keep_default_na=False)
    assert_same_table(mine, cli)
    ok = mine[mine.status == "ok"]
    assert len(ok) > 100 and (mine.status == "failed").sum() > 0
    # The meshes written and returned are the command line's.
    for tree in ok.tree_id[:20]:
        theirs = tmp_path / "cli" / "trees" / f"{tree}.ply"
        assert (meshes / f"{tree}.ply").read_bytes() == theirs.read_bytes()
        v, f = read_ply(theirs)
        np.testing.assert_array_equal(kept[tree][0], v)
        np.testing.assert_array_equal(kept[tree][1], f)


def test_backends_say_what_this_build_has_and_give_one_crown():
    have = crownshape.backends()
    assert have in (("cgal", "rust", "auto"), ("rust", "auto"))
    points = crownshape.read_points(SAMPLE)
    default = crownshape.reconstruct(points)
    # The default is CGAL where it is built in, else Rust.
    assert default.report["backend"] == have[0]
    for backend in have:
        crown = crownshape.reconstruct(points, backend=backend)
        np.testing.assert_array_equal(crown.vertices, default.vertices)
        np.testing.assert_array_equal(crown.faces, default.faces)
        assert crown.alpha == default.alpha and crown.volume == default.volume
    if "cgal" not in have:
        with pytest.raises(crownshape.InputError, match="backend='rust'"):
            crownshape.reconstruct(points, backend="cgal")


def misaligned(points: np.ndarray) -> np.ndarray:
    """`points` as an unpickled array can be: C-contiguous float64 over a byte buffer that
    starts one byte past an 8-byte boundary (pickle protocol 5 with out-of-band buffers, as
    Dask's workers receive arrays)."""
    buffers = []
    data = pickle.dumps(points, protocol=5, buffer_callback=buffers.append)
    raw = buffers[0].raw()
    shifted = bytearray(raw.nbytes + 1)
    shifted[1:] = raw
    out = pickle.loads(data, buffers=[memoryview(shifted)[1:]])
    assert out.flags.c_contiguous and not out.flags.aligned and out.dtype == np.float64
    return out


def test_an_unaligned_c_contiguous_array_is_reconstructed():
    points = crownshape.read_points(SAMPLE)
    reference = crownshape.reconstruct(points, backend="rust", threads=1)
    crown = crownshape.reconstruct(misaligned(points), backend="rust", threads=1)
    np.testing.assert_array_equal(crown.vertices, reference.vertices)
    np.testing.assert_array_equal(crown.faces, reference.faces)
    # The forest's ids arrive the same way.
    ids = np.repeat([1.0, 2.0], [len(points) // 2, len(points) - len(points) // 2])
    unaligned_ids = misaligned(ids.reshape(-1, 1))[:, 0]
    assert not unaligned_ids.flags.aligned
    mine = crownshape.forest(misaligned(points), unaligned_ids, threads=1)
    theirs = crownshape.forest(points, ids, threads=1)
    assert mine.keys() == theirs.keys() and mine["status"] == ["ok", "ok"]
    for name in mine:
        if name != "seconds":
            assert mine[name] == theirs[name], name


def test_the_native_module_says_what_is_wrong_with_an_array_it_cannot_borrow():
    # The package never passes these (it copies them once); a direct caller is told why.
    points = crownshape.read_points(SAMPLE)
    with pytest.raises(crownshape.InputError, match="must be a C-ordered array"):
        crownshape._crownshape.reconstruct(np.asfortranarray(points))
    with pytest.raises(crownshape.InputError, match="not aligned to its element size"):
        crownshape._crownshape.reconstruct(misaligned(points))
