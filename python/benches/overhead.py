"""The binding's overhead over the Rust call, and no copy of the points (docs/BENCHMARKS.md).

    python overhead.py [CLOUD] [ROUNDS]

The Rust example `rust_reconstruct` runs beside this process, reading the cloud once and timing
one call of crownshape::reconstruct per line it is sent; the calls alternate, one Rust, one
Python (crownshape.reconstruct on the same points, timed around the call), the order swapped
every pair, so both see the same machine load (a shared machine's load drifts more between
rounds than the overhead measured). After one untimed call each, ROUNDS pairs (default 30). Prints the medians, the overhead, and the memory figures:
tracemalloc's peak of numpy allocations during a call (numpy reports its buffers to it) for a
C-contiguous float64 array (borrowed) and for a Fortran-ordered one (converted, one copy), and
the peak RSS of a Python process and of the Rust one doing the same read and reconstruct.
"""

import json
import os
import resource
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import crownshape

ROOT = Path(__file__).resolve().parents[2]
CLOUD = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "rtls_pc_tree_leafon.txt"
ROUNDS = int(sys.argv[2]) if len(sys.argv) > 2 else 30
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target" / "python"))


def rust_binary() -> Path:
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--example", "rust_reconstruct"],
        cwd=ROOT / "python",
        check=True,
        env={**os.environ, "CARGO_TARGET_DIR": str(TARGET)},
    )
    return TARGET / "release" / "examples" / "rust_reconstruct"


class Rust:
    def __init__(self, binary: Path):
        self.p = subprocess.Popen([str(binary), str(CLOUD), "-"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def call(self) -> tuple:
        self.p.stdin.write("go\n")
        self.p.stdin.flush()
        wall, cpu = self.p.stdout.readline().split()
        return float(wall), float(cpu)

    def close(self) -> int:
        self.p.stdin.write("quit\n")
        self.p.stdin.flush()
        out = self.p.stdout.read().split()
        self.p.wait()
        return int(out[-1])


def peak_kb(pid="self") -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return 0


def python_peak_rss() -> int:
    # VmHWM, not ru_maxrss: Linux carries ru_maxrss over from the parent through fork and exec.
    hwm = "import pathlib; print([l.split()[1] for l in pathlib.Path('/proc/self/status').read_text().splitlines() if l.startswith('VmHWM')][0])"
    code = "import crownshape, sys; p = crownshape.read_points(sys.argv[1]); crownshape.reconstruct(p); " + hwm
    base = "import numpy, crownshape; " + hwm
    full = int(subprocess.run([sys.executable, "-c", code, str(CLOUD)], capture_output=True, text=True, check=True).stdout)
    empty = int(subprocess.run([sys.executable, "-c", base], capture_output=True, text=True, check=True).stdout)
    return full, empty


def numpy_peak(points) -> int:
    tracemalloc.start()
    tracemalloc.reset_peak()
    crownshape.reconstruct(points)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak


def main():
    binary = rust_binary()
    points = crownshape.read_points(CLOUD)
    rust_side = Rust(binary)
    rust_side.call()
    crownshape.reconstruct(points)
    rust, py, library, rust_cpu, py_cpu = [], [], [], [], []

    def python_call():
        cpu = time.process_time()
        start = time.perf_counter()
        crown = crownshape.reconstruct(points)
        py.append(time.perf_counter() - start)
        py_cpu.append(time.process_time() - cpu)
        library.append(crown.report["timings"]["total_s"])

    def rust_call():
        wall, cpu = rust_side.call()
        rust.append(wall)
        rust_cpu.append(cpu)

    for i in range(ROUNDS):
        if i % 2:
            python_call()
            rust_call()
        else:
            rust_call()
            python_call()
    rust_peak = rust_side.close()
    r, p = statistics.median(rust), statistics.median(py)
    ratios = [b / a for a, b in zip(rust, py)]
    paired = statistics.median(ratios)
    contiguous = numpy_peak(points)
    fortran = numpy_peak(np.asfortranarray(points))
    full, empty = python_peak_rss()
    figures = {
        "cloud": CLOUD.name,
        "points": len(points),
        "array_bytes": points.nbytes,
        "runs_each": len(py),
        "rust_median_s": r,
        "python_median_s": p,
        "overhead_pct": 100 * (p - r) / r,
        "paired_ratio_median": paired,
        # The pairs split by which call ran first (the other process's threads may still be
        # winding down from its call when this one starts).
        "paired_ratio_median_python_first": statistics.median(ratios[1::2]),
        "paired_ratio_median_rust_first": statistics.median(ratios[0::2]),
        # CPU seconds of all the process's threads during a call: the work done, which the
        # machine's load moves much less than the wall time.
        "rust_cpu_median_s": statistics.median(rust_cpu),
        "python_cpu_median_s": statistics.median(py_cpu),
        "cpu_overhead_pct": 100 * (statistics.median(py_cpu) / statistics.median(rust_cpu) - 1),
        "rust_min_s": min(rust),
        "python_min_s": min(py),
        "python_minus_library_stages_median_ms": 1000 * statistics.median(a - b for a, b in zip(py, library)),
        "numpy_peak_bytes_c_contiguous": contiguous,
        "numpy_peak_bytes_fortran": fortran,
        "peak_rss_kb_python": full,
        "peak_rss_kb_python_imports_only": empty,
        "peak_rss_kb_rust": rust_peak,
    }
    print(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
