"""The Dask example's speed on the 10x10 tiling of the lidR plot (docs/BENCHMARKS.md).

    python dask_bench.py [TILES_DIR] [ROUNDS]

The tiles are made first where missing, as the forest benchmark makes them:
`cargo run --release --example tile_plot -- ../shared/data/lidr_mixedconifer_als_plot.laz
TILES_DIR 10 tiles`. Each round runs, in turn: examples/dask_forest.py (a fresh LocalCluster of
worker processes of one thread each, 8 partitions, --timings) with 1 and with 2 workers, and as
the control `crownshape forest` on the same tiles with --threads 1 and 2 (a shared machine's
load shows in both). Prints every run's figures as JSON lines, then the medians, the speed-ups,
the time per tree outside the reconstructions, and a model of 1,000 such tiles on N workers.
"""

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TILES = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("/tmp/tiles10")
ROUNDS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
PARTITIONS = 8
PLOT = Path(os.environ.get("CROWNSHAPE_DATA", ROOT.parent / "shared" / "data")) / "lidr_mixedconifer_als_plot.laz"
CLI = ROOT / "target" / "release" / "crownshape"


def tiles():
    if not TILES.is_dir() or not list(TILES.glob("*.laz")):
        subprocess.run(
            ["cargo", "run", "--release", "--quiet", "--example", "tile_plot", "--", str(PLOT), str(TILES), "10", "tiles"],
            cwd=ROOT,
            check=True,
        )
    return sorted(str(p) for p in TILES.glob("*.laz"))


def run_dask(paths, workers, out):
    cmd = [sys.executable, str(ROOT / "python" / "examples" / "dask_forest.py"), *paths, "-o", out]
    cmd += ["--workers", str(workers), "--partitions", str(PARTITIONS), "--timings"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_cli(paths, threads, out):
    start = time.perf_counter()
    done = subprocess.run([str(CLI), "forest", *paths, "-o", out, "-q", "--threads", str(threads)])
    assert done.returncode in (0, 4)
    return time.perf_counter() - start


def main():
    paths = tiles()
    runs = {1: [], 2: []}
    cli = {1: [], 2: []}
    for _ in range(ROUNDS):
        for workers in (1, 2):
            out = f"/tmp/dask-bench-out-{workers}"
            subprocess.run(["rm", "-rf", out], check=True)
            figures = run_dask(paths, workers, out)
            print(json.dumps(figures), flush=True)
            runs[workers].append(figures)
        for threads in (1, 2):
            out = f"/tmp/dask-bench-cli-{threads}"
            subprocess.run(["rm", "-rf", out], check=True)
            cli[threads].append(run_cli(paths, threads, out))
            print(json.dumps({"cli_threads": threads, "wall_s": cli[threads][-1]}), flush=True)
    trees = runs[1][0]["trees"]
    summary = {}
    for workers, rs in runs.items():
        compute = statistics.median(r["compute_s"] for r in rs)
        busy = [sum(r["task_s_sum"].values()) for r in rs]
        # Worker-seconds not spent computing a task: the scheduler, moving the partitions
        # between processes, idling at the end.
        outside = [r["compute_s"] * workers - b for r, b in zip(rs, busy)]
        # Computing, but not reconstructing a tree: reading, shuffling, the binding, pandas.
        around = [b - r["tree_s_sum"] for r, b in zip(rs, busy)]
        summary[workers] = {
            "compute_s_median": compute,
            "compute_s_runs": [round(r["compute_s"], 2) for r in rs],
            "cluster_start_s_median": statistics.median(r["cluster_start_s"] for r in rs),
            "trees_per_s": trees / compute,
            "busy_worker_s_median": statistics.median(busy),
            "busy_by_task_runs": [{k: round(v, 2) for k, v in r["task_s_sum"].items()} for r in rs],
            "tree_s_median": statistics.median(r["tree_s_sum"] for r in rs),
            "outside_tasks_ms_per_tree": 1000 * statistics.median(outside) / trees,
            "in_tasks_not_trees_ms_per_tree": 1000 * statistics.median(around) / trees,
            "cli_wall_s_runs": [round(t, 2) for t in cli[workers]],
            "cli_trees_per_s": trees / statistics.median(cli[workers]),
        }
    per_round = [a["compute_s"] / b["compute_s"] for a, b in zip(runs[1], runs[2])]
    cli_round = [a / b for a, b in zip(cli[1], cli[2])]
    print(json.dumps({
        "summary": summary,
        "speedup_2_over_1_medians": summary[2]["trees_per_s"] / summary[1]["trees_per_s"],
        "speedup_per_round": [round(x, 2) for x in per_round],
        "cli_speedup_per_round": [round(x, 2) for x in cli_round],
    }, indent=1))
    # The model: 1,000 tiles like these on N workers. A worker's time per tile is the one-worker
    # runs' busy seconds per tile plus their worker-seconds outside tasks per tile (the
    # scheduler's and the transfers' share, which a worker waits through); the tiles spread
    # evenly over the workers; the cluster start is added once. The scheduler works beside the
    # workers, so the wall is at least its time: Dask's docs give about 1 ms per task, and the
    # graph has about 3 tasks per tile and 2 per partition (4 partitions per worker). It leaves
    # out what one machine cannot show: the network between machines.
    one = summary[1]
    n_tiles = len(paths)
    per_tile = (one["busy_worker_s_median"] + one["outside_tasks_ms_per_tree"] * trees / 1000) / n_tiles
    trees_per_tile = trees / n_tiles
    print("\n| workers N | partitions | hours of work | wall s, model | trees/s, model |")
    print("|---:|---:|---:|---:|---:|")
    for n in (1, 2, 8, 32, 128, 512):
        wall = max(1000 * per_tile / n, (3 * 1000 + 2 * 4 * n) * 0.001) + one["cluster_start_s_median"]
        print(f"| {n} | {4 * n} | {1000 * per_tile / 3600:.2f} | {wall:,.1f} | {1000 * trees_per_tile / wall:,.0f} |")
    print(f"\nper tile: {per_tile:.3f} worker-s, {trees_per_tile:.0f} trees")


if __name__ == "__main__":
    main()
