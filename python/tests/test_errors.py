"""Bad input raises the package's typed exceptions with the library's message, never a crash;
the GIL is released during the work; Ctrl-C interrupts a run."""

import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import crownshape
from conftest import REPO

SAMPLE = REPO / "data" / "sample_tree.xyz"


def cube(n=0):
    corners = np.array([[i & 1, i >> 1 & 1, i >> 2] for i in range(8)], dtype=np.float64)
    return np.vstack([corners, np.full((n, 3), 0.5)]) if n else corners


def test_the_exception_types():
    assert issubclass(crownshape.InputError, ValueError)
    assert issubclass(crownshape.LimitError, MemoryError)
    assert issubclass(crownshape.NoValidAlpha, Exception)
    assert crownshape.reconstruct(cube()).valid


@pytest.mark.parametrize(
    "points, message",
    [
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 1]]), "NaN"),
        (np.vstack([cube(), [[np.inf, 0, 0]]]), "inf"),
        (np.zeros((0, 3)), "no points"),
        (np.zeros((3, 3)), ""),
        (cube()[:, :2], "shape"),
        (cube().ravel(), "shape"),
        (cube().reshape(2, 4, 3), "shape"),
        (np.array([["a", "b", "c"]] * 5), "float64"),
        (np.array([[object(), 1, 2]] * 5, dtype=object), "float64"),
        ([[1, 2], [3]], "float64"),
        ("points", ""),
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 3, 0]]), "plane"),
        (np.ones((10, 3)), ""),
    ],
)
def test_bad_points_raise_input_error(points, message):
    with pytest.raises(crownshape.InputError) as e:
        crownshape.reconstruct(points)
    assert message.lower() in str(e.value).lower(), str(e.value)


def test_nan_message_is_the_librarys():
    points = cube()
    points[3, 1] = np.nan
    with pytest.raises(crownshape.InputError, match="point 3"):
        crownshape.reconstruct(points)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"method": "nearest"}, "method"),
        ({"backend": "gpu"}, "backend"),
        ({"search": "binary"}, "search"),
        ({"alpha": -1.0}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"method": "local", "alpha": 1.0}, "alpha applies"),
        ({"alpha0": 1.0}, "alpha0 applies"),
        ({"method": "local", "alpha0": 0.0}, "alpha0"),
        ({"crown_base": "high"}, "crown_base"),
        ({"crown_base": "-1"}, "`-1`"),
        ({"crown_base": -1.0}, "crown"),
        ({"crown_base": [1]}, "crown_base"),
        ({"threads": -1}, "threads"),
        ({"threads": 1.5}, "threads"),
    ],
)
def test_bad_options_raise_input_error(options, message):
    with pytest.raises(crownshape.InputError, match=message):
        crownshape.reconstruct(cube(1), **options)


def test_crown_base_is_spelled_as_on_the_command_line():
    # The library parses the string, so "0.5" is the height 0.5 here as it is for --crown-base.
    points = np.random.default_rng(7).normal(size=(300, 3))
    as_text = crownshape.reconstruct(points, crown_base="0.5").report["selection"]
    as_number = crownshape.reconstruct(points, crown_base=0.5).report["selection"]
    assert as_text == as_number
    assert as_text["crown_base"]["rule"] == "height"


def test_limits_raise_limit_error():
    with pytest.raises(crownshape.LimitError, match="10"):
        crownshape.reconstruct(np.random.default_rng(1).random((100, 3)), max_points=10)
    with pytest.raises(MemoryError):
        crownshape.reconstruct(np.random.default_rng(1).random((100, 3)), max_memory=1000)


def test_files_and_forest_inputs(tmp_path):
    with pytest.raises(crownshape.InputError, match="nothing.xyz"):
        crownshape.read_points(tmp_path / "nothing.xyz")
    bad = tmp_path / "bad.xyz"
    bad.write_text("1 2 3\n4 5 x\n")
    with pytest.raises(crownshape.InputError, match="line 2"):
        crownshape.read_points(bad)
    with pytest.raises(crownshape.InputError, match="tree_id"):
        crownshape.read_cloud(SAMPLE, tree_id="tree_id")
    with pytest.raises(crownshape.InputError, match="one per point"):
        crownshape.forest(cube(), [1, 2])
    with pytest.raises(crownshape.InputError, match="numbers"):
        crownshape.forest(cube(), ["a"] * 8)
    with pytest.raises(crownshape.InputError, match="classes"):
        crownshape.forest(cube(), np.ones(8), classes=np.full(8, 300))
    crown = crownshape.reconstruct(cube(1))
    with pytest.raises(OSError):
        crown.write(tmp_path / "no" / "such" / "dir" / "c.ply")
    with pytest.raises(OSError, match="extension"):
        crown.write(tmp_path / "c.stl")


def test_a_failed_tree_is_a_row_not_an_exception():
    rng = np.random.default_rng(7)
    points = np.vstack([rng.random((200, 3)), rng.random((2, 3)) + 5, rng.random((5, 3))])
    ids = np.r_[np.full(200, 1.0), np.full(2, 2.0), np.full(5, np.nan)]
    table = crownshape.forest(points, ids)
    assert table["tree_id"] == ["1", "2"]
    assert table["status"] == ["ok", "failed"]
    assert table["points"] == [200, 2]
    assert "4" in table["reason"][1]
    assert table["crown_volume"][1] is None and table["crown_volume"][0] > 0


def test_the_gil_is_released_during_the_work():
    points = crownshape.read_points(SAMPLE)
    big = np.vstack([points + [dx, 0, 0] for dx in range(0, 160, 20)])
    done = threading.Event()
    ticks = 0

    def work():
        crownshape.reconstruct(big, threads=1)
        done.set()

    t = threading.Thread(target=work)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    # The main thread ran all along: were the GIL held through the call (an extension that
    # does not release it runs no bytecode, so never hands it over), it would tick once or twice,
    # before and after; released, it ticks about once a millisecond (fewer on a loaded machine).
    assert elapsed > 0.2, elapsed
    assert ticks >= 50, (ticks, elapsed)


INTERRUPT = """
import signal, sys, time
import numpy as np
import crownshape
# Python turns SIGINT into KeyboardInterrupt only if the signal was not ignored when it started;
# a parent that ignores it (a background job of a shell without job control, nohup) would hand
# that on, so the handler is put in place here, as an interactive session has it.
signal.signal(signal.SIGINT, signal.default_int_handler)
rng = np.random.default_rng(3)
kind = sys.argv[1]
print("ready", flush=True)
start = time.perf_counter()
try:
    if kind == "forest":
        points = rng.random((600 * 2000, 3)) + np.repeat(np.arange(600) * 3.0, 2000)[:, None]
        ids = np.repeat(np.arange(600, dtype=np.float64), 2000)
        crownshape.forest(points, ids, threads=1)
    else:
        crownshape.reconstruct(rng.random((300_000, 3)), threads=1)
    print("finished", time.perf_counter() - start)
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - start)
"""


@pytest.mark.parametrize("kind", ["forest", "reconstruct"])
def test_ctrl_c_interrupts_a_long_run(kind):
    p = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(INTERRUPT), kind],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    word, seconds = out.split()
    assert word == "interrupted", out
    if kind == "forest":
        # Trees are checked one by one: the run stops at once.
        assert float(seconds) < 3.0, out
