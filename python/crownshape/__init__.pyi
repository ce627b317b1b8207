"""Type stubs of crownshape (the Python package over the crownshape library)."""

import os
from dataclasses import dataclass
from typing import Any, Dict, List, Literal, Optional, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
# "auto", "none", a height in metres, or a height as a string ("2.5"), as --crown-base takes it.
CrownBase = Union[None, Literal["auto", "none"], float, str]
Method = Literal["global", "local"]
SearchName = Literal["exact", "bisect"]
BackendName = Literal["cgal", "rust", "auto"]

class InputError(ValueError):
    """Bad points (NaN, infinite, too few, coplanar, wrong shape or dtype), a bad option, or an
    unreadable file; the message is the library's."""

class NoValidAlpha(Exception):
    """The global search found no alpha giving a valid crown."""

class LimitError(MemoryError):
    """The cloud is over the point or memory limit."""

class Crown:
    """A reconstructed crown: a closed, outward, 2-manifold triangle mesh and its measures."""
    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """(M, 3) vertices in the input's coordinates."""
    @property
    def faces(self) -> npt.NDArray[np.uint32]:
        """(F, 3) triangles, counter-clockwise seen from outside."""
    @property
    def vertex_points(self) -> npt.NDArray[np.uint32]:
        """The input index of every vertex."""
    @property
    def face_alpha(self) -> Optional[npt.NDArray[np.float64]]:
        """Each face's local alpha (local method), else None."""
    @property
    def alpha(self) -> float: ...
    @property
    def volume(self) -> float: ...
    @property
    def area(self) -> float: ...
    @property
    def valid(self) -> bool: ...
    @property
    def genus(self) -> Optional[int]: ...
    @property
    def components(self) -> int: ...
    @property
    def method(self) -> Literal["exact", "bisect", "fixed", "local"]: ...
    @property
    def metrics(self) -> Dict[str, Any]:
        """The crown metrics, as the report's ``metrics``."""
    @property
    def report(self) -> Dict[str, Any]:
        """The content of ``crownshape reconstruct --report``."""
    def write(self, path: PathLike, *, ascii: bool = False) -> None:
        """Write the mesh (.ply, .obj, .off by extension), atomically."""
    def to_trimesh(self) -> Any:
        """A ``trimesh.Trimesh`` (needs trimesh)."""
    def to_open3d(self) -> Any:
        """An ``open3d.geometry.TriangleMesh`` (needs open3d)."""

@dataclass(frozen=True)
class Cloud:
    points: npt.NDArray[np.float64]
    tree_ids: Optional[npt.NDArray[np.float64]] = None
    classes: Optional[npt.NDArray[np.uint8]] = None
    attribute: Optional[str] = None

def read_points(path: PathLike) -> npt.NDArray[np.float64]:
    """Read a cloud (.xyz .txt .csv .asc .ply .las .laz) as an (N, 3) float64 array."""

def backends() -> Tuple[BackendName, ...]:
    """The triangulation backends this installation has: ("cgal", "rust", "auto") or ("rust", "auto")."""

def read_cloud(path: PathLike, *, tree_id: Optional[str] = None) -> Cloud:
    """Read a cloud with its tree ids and LAS classes, where the file has them."""

def reconstruct(
    points: npt.ArrayLike,
    *,
    method: Method = "global",
    alpha: Optional[float] = None,
    search: SearchName = "exact",
    alpha0: Optional[float] = None,
    backend: Optional[BackendName] = None,
    crown_base: CrownBase = None,
    outliers: bool = False,
    threads: int = 0,
    max_points: Optional[int] = None,
    max_memory: Optional[int] = None,
) -> Crown:
    """Reconstruct the crown of an (N, 3) array-like (borrowed when C-contiguous float64)."""

@overload
def forest(
    points: npt.ArrayLike,
    tree_ids: npt.ArrayLike,
    *,
    classes: Optional[npt.ArrayLike] = None,
    method: Method = "global",
    alpha: Optional[float] = None,
    search: SearchName = "exact",
    alpha0: Optional[float] = None,
    backend: BackendName = "auto",
    crown_base: CrownBase = None,
    outliers: bool = False,
    threads: int = 0,
    max_points: Optional[int] = None,
    max_memory: Optional[int] = None,
    meshes: Optional[PathLike] = None,
    mesh_format: Literal["ply", "obj", "off"] = "ply",
    return_meshes: Literal[False] = False,
    attribute: str = "tree_id",
) -> Dict[str, List[Any]]: ...
@overload
def forest(
    points: npt.ArrayLike,
    tree_ids: npt.ArrayLike,
    *,
    classes: Optional[npt.ArrayLike] = None,
    method: Method = "global",
    alpha: Optional[float] = None,
    search: SearchName = "exact",
    alpha0: Optional[float] = None,
    backend: BackendName = "auto",
    crown_base: CrownBase = None,
    outliers: bool = False,
    threads: int = 0,
    max_points: Optional[int] = None,
    max_memory: Optional[int] = None,
    meshes: Optional[PathLike] = None,
    mesh_format: Literal["ply", "obj", "off"] = "ply",
    return_meshes: Literal[True] = ...,
    attribute: str = "tree_id",
) -> Tuple[
    Dict[str, List[Any]],
    Dict[str, Tuple[npt.NDArray[np.float64], npt.NDArray[np.uint32]]],
]: ...
