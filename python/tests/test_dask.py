"""The Dask example (python/examples/dask_forest.py) on a LocalCluster of two worker processes
gives `crownshape forest`'s table on the shared airborne plot (meshes too), and pools a tree's
points across tiles."""

import os
import sys
from pathlib import Path

import numpy as np
import pytest

import crownshape
from conftest import REPO, assert_same_table, read_ply

pd = pytest.importorskip("pandas")
pytest.importorskip("dask.dataframe")
distributed = pytest.importorskip("dask.distributed")

EXAMPLES = REPO / "python" / "examples"
sys.path.insert(0, str(EXAMPLES))
import dask_forest  # noqa: E402


@pytest.fixture(scope="module")
def client():
    # The worker processes import dask_forest by name, as the test does.
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(EXAMPLES)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    )
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_dask_on_two_workers_gives_the_forest_commands_table(client, scan, run_cli, tmp_path):
    plot = scan("lidr_mixedconifer_als_plot.laz")
    run_cli("forest", plot, "-o", tmp_path / "cli", "-q", codes=(0, 4))
    table = dask_forest.tree_table([str(plot)], str(tmp_path / "dask"), partitions=6)
    assert table.npartitions == 6
    assert len(client.scheduler_info()["workers"]) == 2
    frame, busy = dask_forest.compute(client, table)
    assert busy["read_tile"] > 0 and busy["grow"] > 0, busy
    frame = dask_forest.in_tree_order(frame)
    cli = pd.read_csv(tmp_path / "cli" / "crowns.csv", dtype={"tree_id": str}, keep_default_na=False)
    assert_same_table(frame, cli)
    ok = frame[frame.status == "ok"].tree_id
    assert len(ok) > 100
    written = sorted(p.name for p in (tmp_path / "dask" / "trees").iterdir())
    assert written == sorted(p.name for p in (tmp_path / "cli" / "trees").glob("*.ply"))
    for tree in list(ok)[::25]:
        mine = read_ply(tmp_path / "dask" / "trees" / f"{tree}.ply")
        theirs = read_ply(tmp_path / "cli" / "trees" / f"{tree}.ply")
        np.testing.assert_array_equal(mine[0], theirs[0])
        np.testing.assert_array_equal(mine[1], theirs[1])


def test_the_script_runs_on_a_local_cluster(scan, tmp_path, capsys):
    plot = scan("lidr_mixedconifer_als_plot.laz")
    dask_forest.main([str(plot), "-o", str(tmp_path), "--workers", "1", "--partitions", "2", "--timings"])
    import json

    figures = json.loads(capsys.readouterr().out)
    assert figures["workers"] == 1 and figures["trees"] > 100 and figures["compute_s"] > 0
    table = pd.read_csv(tmp_path / "crowns.csv", dtype={"tree_id": str})
    assert len(table) == figures["trees"] and table.tree_id.is_unique
    assert table.points.sum() == figures["points_in_trees"]


def test_trees_cut_by_a_tile_edge_are_pooled(client, scan, tmp_path):
    cloud = crownshape.read_cloud(scan("lidr_mixedconifer_als_plot.laz"))
    # Two tiles cut at the median x, written as text tiles with the ids as a named column:
    # many trees lie on both.
    west = cloud.points[:, 0] < np.median(cloud.points[:, 0])
    tiles = []
    for k, m in enumerate((west, ~west)):
        path = tmp_path / f"tile{k}.xyz"
        ids = np.where(np.isnan(cloud.tree_ids[m]), -1, cloud.tree_ids[m])
        np.savetxt(path, np.c_[cloud.points[m], ids], fmt=["%.17g"] * 3 + ["%d"], header="x y z treeID", comments="")
        tiles.append(str(path))
    halves = [set(cloud.tree_ids[m][~np.isnan(cloud.tree_ids[m])]) for m in (west, ~west)]
    assert len(halves[0] & halves[1]) > 5
    frame, _ = dask_forest.compute(client, dask_forest.tree_table(tiles, None, partitions=3))
    pooled = dask_forest.in_tree_order(frame)
    # Text tiles have no classes, and -1 is a tree there: compare the trees of the plot.
    pooled = pooled[pooled.tree_id != "-1"].reset_index(drop=True)
    whole = pd.DataFrame(crownshape.forest(cloud.points, cloud.tree_ids, threads=1))
    assert_same_table(pooled, whole)


def on_worker(points, ids, pad):
    """What a worker sees and makes of the arrays it is sent (`pad`, a few bytes, moves the
    arrays' offsets in the message)."""
    crown = crownshape.reconstruct(points, threads=1)
    table = crownshape.forest(points, ids, threads=1)
    return (points.flags.aligned, ids.flags.aligned), crown.vertices, crown.faces, table


def test_a_worker_reconstructs_the_arrays_it_receives(client):
    # A worker unpickles arrays from its network frames at whatever offset they land: they
    # are C-contiguous float64 but often not aligned (seen: 1 to 7 bytes past a multiple of 8),
    # which the package refused as "not C-contiguous".
    points = crownshape.read_points(REPO / "data" / "sample_tree.xyz")
    ids = np.repeat([3.0, 7.0], [len(points) // 2, len(points) - len(points) // 2])
    crown = crownshape.reconstruct(points, threads=1)
    here = crownshape.forest(points, ids, threads=1)
    assert here["status"] == ["ok", "ok"]
    seen = []
    for pad in range(8):
        sent = client.submit(on_worker, points, ids, b"x" * pad, pure=False)
        aligned, vertices, faces, table = sent.result()
        seen.append(aligned)
        np.testing.assert_array_equal(vertices, crown.vertices)
        np.testing.assert_array_equal(faces, crown.faces)
        assert {k: v for k, v in table.items() if k != "seconds"} == {
            k: v for k, v in here.items() if k != "seconds"
        }
    print("aligned (points, ids) on the worker:", seen)
