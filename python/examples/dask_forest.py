"""A crown for every tree of a tiled airborne survey, distributed with Dask.

    python dask_forest.py TILE.laz [TILE.laz ...] -o OUT [--workers 2 | --scheduler ADDRESS]

The graph (dask.dataframe):

1. one task per tile reads it (crownshape.read_cloud: points, tree ids, LAS classes) into a
   pandas partition of its points with a tree (x, y, z, tree_id, class);
2. a shuffle on tree_id (on a distributed cluster, Dask's peer-to-peer shuffle: tasks in
   proportion to the partitions, not their product) brings every tree's points, from whichever
   tiles hold them, into one of P partitions: the ids are pooled across tiles, as
   ``crownshape forest`` pools them;
3. one task per partition runs crownshape.forest on its points on one thread (the worker's),
   writing each tree's mesh to OUT/trees/<tree_id>.ply and returning its rows.

The result is a dask.dataframe of one row per tree with the columns of crowns.csv; the script
writes it as OUT/crowns.csv in tree-id order. On a laptop it starts a LocalCluster of --workers
processes. On a cluster, start the scheduler and workers there (dask-jobqueue's SLURMCluster,
the Dask Kubernetes operator's DaskCluster, or `dask scheduler` / `dask worker`) and give its
address with --scheduler; nothing else changes, as long as the tiles and OUT are on a file
system every worker sees and crownshape is installed on every worker.

Run it with --timings to print the run's figures as one JSON line (the benchmark reads them).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Dict, Optional, Sequence

import numpy as np
import pandas as pd

import crownshape

POINT_COLUMNS = {"x": "f8", "y": "f8", "z": "f8", "tree_id": "f8", "cls": "i2"}


def read_tile(tile: str, tree_id: Optional[str]) -> pd.DataFrame:
    """Task 1: a tile's points with a tree (read_cloud gives NaN for every "no tree" id), one row
    each; `cls` is the LAS class, -1 where the file has none."""
    cloud = crownshape.read_cloud(tile, tree_id=tree_id)
    if cloud.tree_ids is None:
        raise crownshape.InputError(f"{tile}: no tree ids (name the attribute with --tree-id)")
    keep = ~np.isnan(cloud.tree_ids)
    p = cloud.points[keep]
    classes = cloud.classes[keep].astype("i2") if cloud.classes is not None else np.full(len(p), -1, "i2")
    # 0.0 and -0.0 are one tree, as for the forest command.
    frame = pd.DataFrame(
        {"x": p[:, 0], "y": p[:, 1], "z": p[:, 2], "tree_id": cloud.tree_ids[keep] + 0.0, "cls": classes}
    )
    return frame


def grow(part: pd.DataFrame, trees_dir: Optional[str], options: Dict) -> pd.DataFrame:
    """Task 3: the crowns of one partition's trees (every point of each is here), as rows."""
    if len(part) == 0:
        return pd.DataFrame(empty_columns(options))
    points = np.ascontiguousarray(part[["x", "y", "z"]].to_numpy(dtype=np.float64))
    cls = part["cls"].to_numpy()
    # As the forest command: the classes only where every input has them.
    classes = None if (cls < 0).any() else cls.astype(np.uint8)
    columns = crownshape.forest(
        points, part["tree_id"].to_numpy(dtype=np.float64), classes=classes, meshes=trees_dir, threads=1, **options
    )
    return pd.DataFrame(columns)


def empty_columns(options: Dict) -> Dict[str, list]:
    """The table's columns with no rows (the forest of one far point has them all)."""
    one = crownshape.forest(np.zeros((1, 3)), np.zeros(1), threads=1, **options)
    return {name: [] for name in one}


def tree_table(
    tiles: Sequence[str],
    out: Optional[str],
    *,
    partitions: int,
    tree_id: Optional[str] = None,
    options: Optional[Dict] = None,
):
    """The graph: a dask.dataframe of one row per tree (crowns.csv's columns), from `partitions`
    groups of trees. Nothing runs until it is computed."""
    import dask
    import dask.dataframe as dd

    options = dict(options or {})
    trees_dir = None
    if out is not None:
        trees_dir = os.path.join(out, "trees")
        os.makedirs(trees_dir, exist_ok=True)
    read = dask.delayed(read_tile, pure=True)
    meta_points = pd.DataFrame({k: pd.Series(dtype=v) for k, v in POINT_COLUMNS.items()})
    points = dd.from_delayed([read(str(t), tree_id) for t in tiles], meta=meta_points, verify_meta=False)
    pooled = points.shuffle(on="tree_id", npartitions=partitions)
    meta = pd.DataFrame(empty_columns(options))
    return pooled.map_partitions(grow, trees_dir, options, meta=meta, align_dataframes=False)


def compute(client, table):
    """Run the graph on the client's cluster: (the table as pandas, the workers' compute
    seconds summed by kind of task: read_tile, the shuffle's, grow)."""
    from dask.distributed import get_task_stream
    from dask.utils import key_split

    with get_task_stream(client) as stream:
        frame = client.compute(table).result()
    busy: Dict[str, float] = {}
    for task in stream.data:
        kind = key_split(task["key"])
        for step in task["startstops"]:
            if step["action"] == "compute":
                busy[kind] = busy.get(kind, 0.0) + step["stop"] - step["start"]
    return frame, busy


def in_tree_order(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows in the forest command's order: numeric ids ascending."""
    key = pd.to_numeric(frame["tree_id"], errors="coerce")
    return frame.assign(_key=key).sort_values(["_key", "tree_id"]).drop(columns="_key").reset_index(drop=True)


def main(argv: Optional[Sequence[str]] = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tiles", nargs="+", help="LAS/LAZ (or text, PLY) tiles with tree ids")
    ap.add_argument("-o", "--output", required=True, help="folder for crowns.csv and trees/")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="a running scheduler's address (tcp://host:8786)")
    where.add_argument("--workers", type=int, default=2, help="a LocalCluster of N processes")
    ap.add_argument("--partitions", type=int, default=0, help="tree partitions (default 4 per worker)")
    ap.add_argument("--tree-id", help="the tree id attribute (default: the usual names)")
    ap.add_argument("--method", default="global", choices=["global", "local"])
    ap.add_argument("--backend", default="auto", choices=["cgal", "rust", "auto"])
    ap.add_argument("--crown-base", default=None, help="auto, none, or a height in metres")
    ap.add_argument("--timings", action="store_true", help="print the run's figures as JSON")
    a = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    started = time.perf_counter()
    if a.scheduler:
        client = Client(a.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(
            n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=":0"
        )
        client = Client(cluster)
    workers = len(client.scheduler_info()["workers"])
    partitions = a.partitions or 4 * max(workers, 1)
    crown_base = a.crown_base
    if crown_base not in (None, "auto", "none"):
        crown_base = float(crown_base)
    options = {"method": a.method, "backend": a.backend, "crown_base": crown_base}
    os.makedirs(a.output, exist_ok=True)
    ready = time.perf_counter()
    table = tree_table(a.tiles, a.output, partitions=partitions, tree_id=a.tree_id, options=options)
    frame, busy = compute(client, table)
    computed = time.perf_counter()
    frame = in_tree_order(frame)
    frame.to_csv(Path(a.output) / "crowns.csv", index=False)
    ok = int((frame.status == "ok").sum())
    figures = {
        "tiles": len(a.tiles),
        "workers": workers,
        "partitions": partitions,
        "points_in_trees": int(frame.points.sum()),
        "trees": len(frame),
        "crowns": ok,
        "cluster_start_s": ready - started,
        "compute_s": computed - ready,
        "tree_s_sum": float(frame.seconds.sum()),
        "task_s_sum": busy,
    }
    client.close()
    if cluster is not None:
        cluster.close()
    if a.timings:
        print(json.dumps(figures))
    else:
        print(
            f"{figures['trees']} trees ({ok} crowns) from {len(a.tiles)} tiles on {workers} "
            f"workers in {figures['compute_s']:.2f} s -> {a.output}"
        )


if __name__ == "__main__":
    main()
