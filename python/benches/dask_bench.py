"""The Dask example's speed on the 10x10 tiling of the lidR plot (docs/BENCHMARKS.md).

    python dask_bench.py [TILES_DIR] [ROUNDS]

The tiles are made first where missing, as the forest benchmark makes them:
`cargo run --release --example tile_plot -- ../shared/data/lidr_mixedconifer_als_plot.laz
TILES_DIR 10 tiles`. Each round runs examples/dask_forest.py (a fresh LocalCluster of worker
processes of one thread each) with 1 and then 2 workers, the same 8 buckets, and --timings;
prints every run's figures as JSON lines, then the medians, the speed-up, the overhead per tree,
and a model of 1,000 such tiles on N workers built from those figures.
"""

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TILES = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("/tmp/tiles10")
ROUNDS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
BUCKETS = 8
PLOT = Path(os.environ.get("CROWNSHAPE_DATA", ROOT.parent / "shared" / "data")) / "lidr_mixedconifer_als_plot.laz"


def tiles():
    if not TILES.is_dir() or not list(TILES.glob("*.laz")):
        subprocess.run(
            ["cargo", "run", "--release", "--quiet", "--example", "tile_plot", "--", str(PLOT), str(TILES), "10", "tiles"],
            cwd=ROOT,
            check=True,
        )
    return sorted(str(p) for p in TILES.glob("*.laz"))


def run(paths, workers, out):
    cmd = [sys.executable, str(ROOT / "python" / "examples" / "dask_forest.py"), *paths, "-o", out]
    cmd += ["--workers", str(workers), "--buckets", str(BUCKETS), "--timings"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    paths = tiles()
    runs = {1: [], 2: []}
    for _ in range(ROUNDS):
        for workers in (1, 2):
            out = f"/tmp/dask-bench-out-{workers}"
            subprocess.run(["rm", "-rf", out], check=True)
            figures = run(paths, workers, out)
            print(json.dumps(figures), flush=True)
            runs[workers].append(figures)
    summary = {}
    for workers, rs in runs.items():
        compute = statistics.median(r["compute_s"] for r in rs)
        trees = rs[0]["trees"]
        busy = [r["read_s_sum"] + r["bucket_task_s_sum"] for r in rs]
        # Worker-seconds not spent inside a task: scheduling, moving the parts between
        # processes, serialising, idling at the end.
        outside = [r["compute_s"] * workers - b for r, b in zip(rs, busy)]
        # Inside the bucket tasks but not in a tree's reconstruction: concatenating the parts,
        # the binding, the DataFrame.
        around = [r["bucket_task_s_sum"] - r["tree_s_sum"] for r in rs]
        summary[workers] = {
            "compute_s_median": compute,
            "compute_s_runs": [round(r["compute_s"], 2) for r in rs],
            "cluster_start_s_median": statistics.median(r["cluster_start_s"] for r in rs),
            "trees": trees,
            "trees_per_s": trees / compute,
            "busy_worker_s_median": statistics.median(busy),
            "read_s_median": statistics.median(r["read_s_sum"] for r in rs),
            "tree_s_median": statistics.median(r["tree_s_sum"] for r in rs),
            "outside_tasks_ms_per_tree": 1000 * statistics.median(outside) / trees,
            "inside_tasks_not_trees_ms_per_tree": 1000 * statistics.median(around) / trees,
        }
    speedup = summary[2]["trees_per_s"] / summary[1]["trees_per_s"]
    print(json.dumps({"summary": summary, "speedup_2_over_1": speedup}, indent=1))
    # The model: 1,000 tiles like these (205 trees each) on N workers. The work is the
    # one-worker run's busy seconds per tile; each tree adds the two-worker run's overhead
    # (worker-seconds outside and around the reconstructions), spread over the workers; and the
    # scheduler handles every task in turn: 1 read, B getitems per tile, and B bucket tasks.
    one, two = summary[1], summary[2]
    tiles_here = len(paths)
    work_per_tile = one["busy_worker_s_median"] / tiles_here
    trees_per_tile = one["trees"] / tiles_here
    overhead_per_tree = (two["outside_tasks_ms_per_tree"] + two["inside_tasks_not_trees_ms_per_tree"]) / 1000
    # The scheduler's time per task, from the two-worker runs' worker-seconds outside tasks
    # over the tasks they ran (an upper bound: it includes the transfers and the idle tail).
    tasks_here = tiles_here * (1 + BUCKETS) + BUCKETS
    per_task = (two["outside_tasks_ms_per_tree"] / 1000 * two["trees"]) / 2 / tasks_here
    print("\n| workers N | buckets | tasks | work s (1000 tiles / N) | overhead s | scheduler s (tasks x per-task) | total s | trees/s |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in (1, 2, 8, 32, 128, 512):
        buckets = 4 * n
        tasks = 1000 * (1 + buckets) + buckets
        work = 1000 * work_per_tile / n
        over = 1000 * trees_per_tile * overhead_per_tree / n
        sched = tasks * per_task
        total = max(work + over, sched) + one["cluster_start_s_median"]
        print(f"| {n} | {buckets} | {tasks:,} | {work:.1f} | {over:.1f} | {sched:.1f} | {total:.1f} | {1000 * trees_per_tile / total:,.0f} |")
    print(f"\nper tile: {work_per_tile:.3f} worker-s, {trees_per_tile:.0f} trees; overhead {1000 * overhead_per_tree:.2f} ms/tree; per task {1000 * per_task:.2f} ms")


if __name__ == "__main__":
    main()
