"""The Dask example (python/examples/dask_forest.py) on a LocalCluster of two worker processes
gives `crownshape forest`'s table on the shared airborne plot, and pools a tree's points
across tiles."""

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
    table, stats = dask_forest.tree_table([str(plot)], str(tmp_path / "dask"), buckets=6)
    assert table.npartitions == 6
    assert len(client.scheduler_info()["workers"]) == 2
    frame, stats = dask_forest.compute(client, table, stats)
    assert sorted(frame.bucket.unique()) == list(range(6))
    frame = dask_forest.in_tree_order(frame).drop(columns=["bucket", "task_seconds"])
    cli = pd.read_csv(tmp_path / "cli" / "crowns.csv", dtype={"tree_id": str}, keep_default_na=False)
    assert_same_table(frame, cli)
    points, without, _ = stats[0]
    assert points == len(crownshape.read_points(plot)) and without > 0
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
    dask_forest.main([str(plot), "-o", str(tmp_path), "--workers", "1", "--buckets", "2", "--timings"])
    import json

    figures = json.loads(capsys.readouterr().out)
    assert figures["workers"] == 1 and figures["trees"] > 100 and figures["compute_s"] > 0
    table = pd.read_csv(tmp_path / "crowns.csv", dtype={"tree_id": str})
    assert len(table) == figures["trees"] and table.tree_id.is_unique


def test_trees_cut_by_a_tile_edge_are_pooled(scan):
    cloud = crownshape.read_cloud(scan("lidr_mixedconifer_als_plot.laz"))
    whole = pd.DataFrame(crownshape.forest(cloud.points, cloud.tree_ids, classes=cloud.classes, threads=1))
    # Two tiles cut at the median x: many trees lie on both.
    west = cloud.points[:, 0] < np.median(cloud.points[:, 0])
    tiles = [
        (cloud.points[m], cloud.tree_ids[m], cloud.classes[m]) for m in (west, ~west)
    ]
    ids = [set(t[1][~np.isnan(t[1])]) for t in tiles]
    assert len(ids[0] & ids[1]) > 5
    buckets = 3
    split = [dask_forest.split(*t, buckets)[0] for t in tiles]
    frames = [
        dask_forest.grow_bucket(k, [parts[k] for parts in split], None, {}) for k in range(buckets)
    ]
    pooled = dask_forest.in_tree_order(pd.concat(frames)).drop(columns=["bucket", "task_seconds"])
    assert_same_table(pooled, whole)
