"""crownshape: the shape of a tree crown from a LiDAR point cloud.

A crown is a closed, outward-oriented, 2-manifold triangle mesh that encloses every point,
found by alpha shapes over a 3D Delaunay triangulation (CGAL, or a pure-Rust backend).

    >>> import crownshape
    >>> points = crownshape.read_points("tree.laz")          # (N, 3) float64
    >>> crown = crownshape.reconstruct(points)               # the GIL is released meanwhile
    >>> crown.volume, crown.alpha, crown.valid
    >>> crown.metrics["tree_height"]
    >>> crown.write("crown.ply")

A segmented plot, one crown per tree, as columns for pandas:

    >>> cloud = crownshape.read_cloud("plot.laz")            # points, tree ids, classes
    >>> import pandas as pd
    >>> table = pd.DataFrame(crownshape.forest(cloud.points, cloud.tree_ids))

Errors are :class:`InputError` (a ``ValueError``: bad points or options, an unreadable file),
:class:`NoValidAlpha` and :class:`LimitError` (a ``MemoryError``), each with the library's
message. Ctrl-C interrupts a run (between its stages) with ``KeyboardInterrupt``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _crownshape
from ._crownshape import InputError, LimitError, NoValidAlpha

__all__ = [
    "Cloud",
    "Crown",
    "InputError",
    "LimitError",
    "NoValidAlpha",
    "backends",
    "forest",
    "read_cloud",
    "read_points",
    "reconstruct",
]
__version__ = _crownshape.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _native(values: Any, dtype: Any, what: str) -> np.ndarray:
    """`values` as an array the native module can borrow: C-contiguous, aligned, of the
    machine's byte order and `dtype`. An array that already is one is passed as it is (no
    copy); anything else is converted with one copy. `np.ascontiguousarray` alone would pass an
    unaligned array through (one unpickled from a byte buffer at an odd offset, as Dask's
    workers receive them), which cannot be borrowed."""
    if isinstance(values, np.ndarray):
        flags = values.flags
        if values.dtype == dtype and values.dtype.isnative and flags.c_contiguous and flags.aligned:
            return values
    try:
        return np.array(values, dtype=dtype, order="C", copy=True)
    except (TypeError, ValueError) as e:
        raise InputError(f"{what} must be numbers ({np.dtype(dtype).name}): {e}") from None


def _points(points: Any) -> np.ndarray:
    """`points` as an (N, 3) C-contiguous aligned float64 array (see `_native`); anything that
    is not (N, 3) is an InputError."""
    array = _native(points, np.float64, "points")
    if array.ndim != 2 or array.shape[1] != 3:
        raise InputError(f"points must be an (N, 3) array, not of shape {array.shape}")
    return array


def _ids(tree_ids: Any, n: int) -> np.ndarray:
    ids = _native(tree_ids, np.float64, "tree_ids")
    if ids.ndim != 1 or ids.shape[0] != n:
        raise InputError(f"tree_ids must be one per point ({n}), not of shape {ids.shape}")
    return ids


def _classes(classes: Any, n: int) -> Optional[np.ndarray]:
    if classes is None:
        return None
    c = np.asarray(classes)
    if c.ndim != 1 or c.shape[0] != n:
        raise InputError(f"classes must be one per point ({n}), not of shape {c.shape}")
    if c.dtype != np.uint8:
        if not np.issubdtype(c.dtype, np.integer) or c.size and (c.min() < 0 or c.max() > 255):
            raise InputError("classes must be LAS classes, integers 0 to 255")
    return np.ascontiguousarray(c, dtype=np.uint8)


class Crown:
    """A reconstructed crown.

    Attributes:
        vertices: (M, 3) float64, the mesh's vertices in the input's coordinates (they are
            input points, bit for bit).
        faces: (F, 3) uint32, triangles counter-clockwise seen from outside (outward normals).
        alpha: the global method's alpha; the local method's base radius alpha0.
        volume: enclosed volume (cubic input units).
        area: surface area (square input units).
        valid: whether the crown is a closed 2-manifold enclosing every point (always true but
            for a fixed ``alpha``).
        genus, components, method: the surface's genus, its connected components, and
            ``exact``, ``bisect``, ``fixed`` or ``local``.
        metrics: dict of the crown metrics (tree height, crown base, volume, projected area,
            diameters, convex hull, centroid), as the report's ``metrics``.
        report: dict, the content of ``crownshape reconstruct --report`` (the ``input`` is
            ``null`` for an array; ``read_s`` and ``write_s`` are zero).
    """

    __slots__ = ("_native", "_vertices", "_faces", "_report", "_metrics")

    def __init__(self, native: "_crownshape.NativeCrown") -> None:
        self._native = native
        self._vertices: Optional[np.ndarray] = None
        self._faces: Optional[np.ndarray] = None
        self._report: Optional[Dict[str, Any]] = None
        self._metrics: Optional[Dict[str, Any]] = None

    @property
    def vertices(self) -> np.ndarray:
        if self._vertices is None:
            self._vertices = self._native.vertices()
        return self._vertices

    @property
    def faces(self) -> np.ndarray:
        if self._faces is None:
            self._faces = self._native.faces()
        return self._faces

    @property
    def vertex_points(self) -> np.ndarray:
        """The input index (uint32) of every vertex."""
        return self._native.vertex_points()

    @property
    def face_alpha(self) -> Optional[np.ndarray]:
        """Each face's local alpha (the local method), else None."""
        return self._native.face_alpha()

    @property
    def alpha(self) -> float:
        return self._native.alpha

    @property
    def volume(self) -> float:
        return self._native.volume

    @property
    def area(self) -> float:
        return self._native.area

    @property
    def valid(self) -> bool:
        return self._native.valid

    @property
    def genus(self) -> Optional[int]:
        return self._native.genus

    @property
    def components(self) -> int:
        return self._native.components

    @property
    def method(self) -> str:
        return self._native.method

    @property
    def metrics(self) -> Dict[str, Any]:
        if self._metrics is None:
            text = self._native.metrics_json()
            self._metrics = json.loads(text) if text is not None else {}
        return self._metrics

    @property
    def report(self) -> Dict[str, Any]:
        if self._report is None:
            self._report = json.loads(self._native.report_json())
        return self._report

    def write(self, path: PathLike, *, ascii: bool = False) -> None:
        """Write the mesh, the format by extension: ``.ply`` (binary, or ASCII with ``ascii``),
        ``.obj`` or ``.off``; atomically (a failure leaves no file). Raises OSError."""
        self._native.write(os.fspath(path), ascii)

    def to_trimesh(self):
        """The crown as a ``trimesh.Trimesh`` (needs the trimesh package)."""
        try:
            import trimesh
        except ImportError:
            raise ImportError("Crown.to_trimesh needs trimesh: pip install trimesh") from None
        return trimesh.Trimesh(vertices=self.vertices, faces=self.faces, process=False)

    def to_open3d(self):
        """The crown as an ``open3d.geometry.TriangleMesh`` (needs the open3d package)."""
        try:
            import open3d
        except ImportError:
            raise ImportError("Crown.to_open3d needs open3d: pip install open3d") from None
        return open3d.geometry.TriangleMesh(
            open3d.utility.Vector3dVector(self.vertices),
            open3d.utility.Vector3iVector(self.faces.astype(np.int32)),
        )

    def __repr__(self) -> str:
        return (
            f"Crown({self.method}, alpha={self.alpha:.6g}, volume={self.volume:.6g}, "
            f"area={self.area:.6g}, {len(self.faces)} faces, valid={self.valid})"
        )


@dataclass(frozen=True)
class Cloud:
    """A point cloud as read from a file.

    Attributes:
        points: (N, 3) float64 coordinates, in file order.
        tree_ids: (N,) float64 tree id per point (NaN: no tree), where the file has them.
        classes: (N,) uint8 LAS classification, for LAS/LAZ files.
        attribute: the attribute the tree ids came from (``treeID``, ``point_source_id``...).
    """

    points: np.ndarray
    tree_ids: Optional[np.ndarray] = None
    classes: Optional[np.ndarray] = None
    attribute: Optional[str] = None


def backends() -> tuple:
    """The triangulation backends this installation has, by name: ``("cgal", "rust", "auto")``
    where CGAL is built in (the Linux wheel, a source build), ``("rust", "auto")`` in the
    pure-Rust wheel. Both backends return the same tetrahedra, so the same crowns."""
    return tuple(_crownshape.backends())


def read_points(path: PathLike) -> np.ndarray:
    """Read a point cloud (``.xyz .txt .csv .asc .ply .las .laz``) as an (N, 3) float64 array.

    Raises InputError for a missing or malformed file, a bad coordinate, or a cloud with no 3D
    shape (fewer than four distinct points, all on a plane)."""
    points, _, _, _ = _crownshape.read_cloud(os.fspath(path))
    return points


def read_cloud(path: PathLike, *, tree_id: Optional[str] = None) -> Cloud:
    """Read a cloud with its tree ids (the attribute ``tree_id``, or the first of the usual
    names: treeID, tree_id, TreeID, final_segs, instance, PredInstance) and its LAS classes,
    where the file has them. Unlike :func:`read_points` it accepts any number of points (a tile
    of a plot may hold a few)."""
    points, classes, ids, attribute = _crownshape.read_cloud(
        os.fspath(path), with_ids=True, tree_id=tree_id, whole=False
    )
    return Cloud(points=points, tree_ids=ids, classes=classes, attribute=attribute)


def reconstruct(
    points: Any,
    *,
    method: str = "global",
    alpha: Optional[float] = None,
    search: str = "exact",
    alpha0: Optional[float] = None,
    backend: Optional[str] = None,
    crown_base: Union[None, str, float] = None,
    outliers: bool = False,
    threads: int = 0,
    max_points: Optional[int] = None,
    max_memory: Optional[int] = None,
) -> Crown:
    """Reconstruct the crown of ``points``, an (N, 3) array-like; a C-contiguous float64 array
    is borrowed, not copied.

    Args:
        method: ``"global"`` (one alpha for the cloud) or ``"local"`` (a small alpha0, each
            defect repaired where it is).
        alpha: a fixed alpha for the global method (the crown may then be invalid).
        search: the global method's search, ``"exact"`` or ``"bisect"``.
        alpha0: the local method's base radius (default: its automatic rule).
        backend: ``"cgal"``, ``"rust"`` or ``"auto"`` (the Rust backend below 10,000 points, CGAL
            from there): the same crown. ``None``: ``"cgal"`` where this installation has it,
            else ``"rust"`` (see :func:`backends`); asking for one it lacks is an InputError.
        crown_base: ``None``/``"none"``, ``"auto"`` (from the vertical profile), or a height in
            metres above the ground (a number, or a string such as ``"2.5"`` as the command
            line's ``--crown-base`` takes it); the points below it are the stem.
        outliers: remove statistical outliers first.
        threads: threads for the run; 0 for all cores.
        max_points, max_memory: refuse (LimitError) a cloud of more points, or whose estimated
            peak memory is more bytes (default: the 32-bit cell-id limit, no memory limit).

    The command line's rules hold: ``alpha``/``search`` belong to the global method and
    ``alpha0`` to the local one. Raises InputError, NoValidAlpha, LimitError; KeyboardInterrupt
    on Ctrl-C.
    """
    native = _crownshape.reconstruct(
        _points(points),
        method=method,
        alpha=alpha,
        search=search,
        alpha0=alpha0,
        backend=backend,
        crown_base=crown_base,
        outliers=outliers,
        threads=_threads(threads),
        max_points=max_points,
        max_memory=max_memory,
    )
    return Crown(native)


def _threads(threads: int) -> int:
    if not isinstance(threads, (int, np.integer)) or isinstance(threads, bool) or threads < 0:
        raise InputError(f"threads must be a non-negative integer, not {threads!r}")
    return int(threads)


def forest(
    points: Any,
    tree_ids: Any,
    *,
    classes: Any = None,
    method: str = "global",
    alpha: Optional[float] = None,
    search: str = "exact",
    alpha0: Optional[float] = None,
    backend: str = "auto",
    crown_base: Union[None, str, float] = None,
    outliers: bool = False,
    threads: int = 0,
    max_points: Optional[int] = None,
    max_memory: Optional[int] = None,
    meshes: Optional[PathLike] = None,
    mesh_format: str = "ply",
    return_meshes: bool = False,
    attribute: str = "tree_id",
) -> Any:
    """A crown for every tree of a segmented cloud, as a dict of columns: the columns of
    ``crownshape forest``'s ``crowns.csv`` (tree_id, status, reason, points, points_used, the
    metrics, alpha or alpha0, faces, genus, components, seconds), one entry per tree in tree-id
    order; ``pandas.DataFrame(crownshape.forest(...))`` makes the table.

    Point ``i`` belongs to tree ``tree_ids[i]``; NaN, infinite or huge ids (lidR's NA) mean no
    tree. Points are pooled by id and sorted as the forest command does, so the crowns are its
    crowns. A tree that fails has ``status`` "failed" and the reason; the run goes on.

    Args:
        classes: LAS classes per point (for ``crown_base`` heights above class-2 ground).
        meshes: a folder to write each tree's mesh into, as ``<tree_id>.<mesh_format>``.
        return_meshes: return ``(columns, meshes)``, ``meshes`` a dict tree_id -> (vertices,
            faces) of the trees with a crown.
        Other options: as :func:`reconstruct`, but ``backend`` is ``"auto"`` by default (each
        tree's backend by its size, as the command line's forest); ``threads=0`` uses all cores,
        small trees side by side, one thread each.
    """
    xyz = _points(points)
    ids = _ids(tree_ids, xyz.shape[0])
    header, rows, kept = _crownshape.forest(
        xyz,
        ids,
        _classes(classes, xyz.shape[0]),
        method=method,
        alpha=alpha,
        search=search,
        alpha0=alpha0,
        backend=backend,
        crown_base=crown_base,
        outliers=outliers,
        threads=_threads(threads),
        max_points=max_points,
        max_memory=max_memory,
        attribute=attribute,
        meshes_dir=None if meshes is None else os.fspath(meshes),
        mesh_format=mesh_format,
        keep_meshes=return_meshes,
    )
    names = header.split(",")
    columns: Dict[str, List[Any]] = {name: [] for name in names}
    for text in rows:
        row = json.loads(text)
        for name in names:
            # A row names its alpha "alpha" whichever the method; the header says "alpha0"
            # for the local one.
            columns[name].append(row.get("alpha" if name == "alpha0" else name))
    if return_meshes:
        return columns, {tree: (v, f) for tree, v, f in kept}
    return columns
