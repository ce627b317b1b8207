"""A crown for every tree of a tiled airborne survey, distributed with Dask.

    python dask_forest.py TILE.laz [TILE.laz ...] -o OUT [--workers 2 | --scheduler ADDRESS]

The graph (dask.delayed):

1. one task per tile reads it (crownshape.read_cloud: points, tree ids, LAS classes) and splits
   its points by tree id into B buckets (a hash of the id), so every tree's points, from
   whichever tiles hold them, meet in one bucket: the ids are pooled across tiles, as
   ``crownshape forest`` pools them;
2. one task per bucket takes its part of every tile and runs crownshape.forest on it, one
   thread (the worker's), writing each tree's mesh to OUT/trees/<tree_id>.ply and returning its
   rows as a pandas DataFrame;
3. dask.dataframe.from_delayed makes the per-tree table of the buckets: one row per tree, the
   columns of crowns.csv. It is written as OUT/crowns.csv in tree-id order.

On a laptop it starts a LocalCluster of --workers processes. On a cluster, start the
scheduler and workers there (dask-jobqueue's SLURMCluster, the Dask Kubernetes operator's
DaskCluster, or `dask scheduler` / `dask worker`) and give its address with --scheduler; nothing
else changes, as long as the tiles and OUT are on a file system every worker sees.

Run it with --timings to print the run's figures as one JSON line (the benchmark reads them).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import pandas as pd

import crownshape

# A bucket's part of one tile: points (n, 3), tree ids (n,), classes (n,) or None.
Part = Tuple[np.ndarray, np.ndarray, Optional[np.ndarray]]


def bucket_of(ids: np.ndarray, buckets: int) -> np.ndarray:
    """The bucket of every id: a mix of the id's bits (0.0 and -0.0 alike), modulo B."""
    bits = (ids + 0.0).view(np.uint64)
    mixed = (bits ^ (bits >> np.uint64(31))) * np.uint64(0x9E3779B97F4A7C15)
    return ((mixed >> np.uint64(32)) % np.uint64(buckets)).astype(np.int64)


def split(points: np.ndarray, ids: np.ndarray, classes: Optional[np.ndarray], buckets: int):
    """One tile's points with a tree, split into `buckets` parts by tree id; and its points
    without a tree (NaN ids: read_cloud gives NaN for every "no tree" value)."""
    has_tree = ~np.isnan(ids)
    points, ids = points[has_tree], ids[has_tree]
    classes = None if classes is None else classes[has_tree]
    b = bucket_of(ids, buckets)
    order = np.argsort(b, kind="stable")
    bounds = np.searchsorted(b[order], np.arange(buckets + 1))
    parts: List[Part] = []
    for k in range(buckets):
        take = order[bounds[k] : bounds[k + 1]]
        parts.append((points[take], ids[take], None if classes is None else classes[take]))
    return parts, int((~has_tree).sum())


def read_and_split(tile: str, buckets: int, tree_id: Optional[str]):
    """Task 1: read a tile and split it. Returns (parts, points, points without a tree,
    seconds)."""
    start = time.perf_counter()
    cloud = crownshape.read_cloud(tile, tree_id=tree_id)
    if cloud.tree_ids is None:
        raise crownshape.InputError(f"{tile}: no tree ids (name the attribute with --tree-id)")
    parts, without = split(cloud.points, cloud.tree_ids, cloud.classes, buckets)
    return parts, len(cloud.points), without, time.perf_counter() - start


def grow_bucket(
    bucket: int, parts: Sequence[Part], trees_dir: Optional[str], options: Dict
) -> pd.DataFrame:
    """Task 2: the crowns of one bucket's trees, from its parts of every tile; the rows carry
    the bucket and the task's seconds."""
    start = time.perf_counter()
    points = np.concatenate([p[0] for p in parts]) if parts else np.zeros((0, 3))
    ids = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0)
    # As the forest command: the classes only where every input has them.
    classes = None
    if parts and all(p[2] is not None for p in parts):
        classes = np.concatenate([p[2] for p in parts])
    if len(points) == 0:
        frame = pd.DataFrame(empty_columns(options))
    else:
        frame = pd.DataFrame(
            crownshape.forest(points, ids, classes=classes, meshes=trees_dir, threads=1, **options)
        )
    frame["bucket"] = bucket
    frame["task_seconds"] = time.perf_counter() - start
    return frame


def empty_columns(options: Dict) -> Dict[str, list]:
    """The table's columns with no rows (the forest of one far point has them all)."""
    one = crownshape.forest(np.zeros((1, 3)), np.zeros(1), threads=1, **options)
    return {name: [] for name in one}


def tree_table(
    tiles: Sequence[str],
    out: Optional[str],
    *,
    buckets: int,
    tree_id: Optional[str] = None,
    options: Optional[Dict] = None,
):
    """The graph: a dask.dataframe of one row per tree (crowns.csv's columns, plus its bucket
    and the bucket task's seconds), and the delayed per-tile statistics (points, points without a tree, read
    seconds). Nothing runs until they are computed."""
    import dask
    import dask.dataframe as dd

    options = dict(options or {})
    trees_dir = None
    if out is not None:
        trees_dir = os.path.join(out, "trees")
        os.makedirs(trees_dir, exist_ok=True)
    read = dask.delayed(read_and_split, nout=4, pure=True)
    per_tile = [read(str(t), buckets, tree_id, dask_key_name=f"read-{i}") for i, t in enumerate(tiles)]
    grow = dask.delayed(grow_bucket, pure=True)
    frames = [
        grow(k, [tile[0][k] for tile in per_tile], trees_dir, options, dask_key_name=f"grow-{k}")
        for k in range(buckets)
    ]
    meta = pd.DataFrame(empty_columns(options)).assign(
        bucket=pd.Series(dtype=int), task_seconds=pd.Series(dtype=float)
    )
    table = dd.from_delayed(frames, meta=meta, verify_meta=False)
    stats = [dask.delayed(tuple)([t[1], t[2], t[3]]) for t in per_tile]
    return table, stats


def compute(client, table, stats):
    """Run the graph on the client's cluster: (the table as pandas, the tiles' statistics).
    The two share the read tasks (same keys), which run once."""
    frame, tiles = client.compute(table), client.compute(stats)
    return frame.result(), client.gather(tiles)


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
    ap.add_argument("--buckets", type=int, default=0, help="tree buckets (default 4 per worker)")
    ap.add_argument("--tree-id", help="the tree id attribute (default: the usual names)")
    ap.add_argument("--method", default="global", choices=["global", "local"])
    ap.add_argument("--backend", default="cgal", choices=["cgal", "rust"])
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
    buckets = a.buckets or 4 * max(workers, 1)
    crown_base = a.crown_base
    if crown_base not in (None, "auto", "none"):
        crown_base = float(crown_base)
    options = {"method": a.method, "backend": a.backend, "crown_base": crown_base}
    os.makedirs(a.output, exist_ok=True)
    ready = time.perf_counter()
    table, stats = tree_table(a.tiles, a.output, buckets=buckets, tree_id=a.tree_id, options=options)
    frame, stats = compute(client, table, stats)
    frame = in_tree_order(frame)
    computed = time.perf_counter()
    frame.drop(columns=["bucket", "task_seconds"]).to_csv(Path(a.output) / "crowns.csv", index=False)
    ok = int((frame.status == "ok").sum())
    figures = {
        "tiles": len(a.tiles),
        "workers": workers,
        "buckets": buckets,
        "points": int(sum(s[0] for s in stats)),
        "points_without_tree": int(sum(s[1] for s in stats)),
        "trees": len(frame),
        "crowns": ok,
        "cluster_start_s": ready - started,
        "compute_s": computed - ready,
        "read_s_sum": float(sum(s[2] for s in stats)),
        "tree_s_sum": float(frame.seconds.sum()),
        "bucket_task_s_sum": float(frame.groupby("bucket").task_seconds.first().sum()),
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
