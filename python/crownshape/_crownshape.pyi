"""The native half of crownshape (PyO3); use the ``crownshape`` package instead."""

import os
from typing import Any, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class InputError(ValueError): ...
class NoValidAlpha(Exception): ...
class LimitError(MemoryError): ...

class NativeCrown:
    alpha: float
    volume: float
    area: float
    valid: bool
    genus: Optional[int]
    components: int
    method: str
    def vertices(self) -> npt.NDArray[np.float64]: ...
    def faces(self) -> npt.NDArray[np.uint32]: ...
    def vertex_points(self) -> npt.NDArray[np.uint32]: ...
    def face_alpha(self) -> Optional[npt.NDArray[np.float64]]: ...
    def metrics_json(self) -> Optional[str]: ...
    def report_json(self) -> str: ...
    def write(self, path: Union[str, os.PathLike[str]], ascii: bool = False) -> None: ...

def reconstruct(
    points: npt.NDArray[np.float64],
    *,
    method: str = "global",
    alpha: Optional[float] = None,
    search: str = "exact",
    alpha0: Optional[float] = None,
    backend: Optional[str] = None,
    crown_base: Any = None,
    outliers: bool = False,
    threads: int = 0,
    max_points: Optional[int] = None,
    max_memory: Optional[int] = None,
) -> NativeCrown: ...
def backends() -> List[str]: ...
def read_cloud(
    path: Union[str, os.PathLike[str]],
    *,
    with_ids: bool = False,
    tree_id: Optional[str] = None,
    whole: bool = True,
) -> Tuple[
    npt.NDArray[np.float64],
    Optional[npt.NDArray[np.uint8]],
    Optional[npt.NDArray[np.float64]],
    Optional[str],
]: ...
def forest(
    points: npt.NDArray[np.float64],
    tree_ids: npt.NDArray[np.float64],
    classes: Optional[npt.NDArray[np.uint8]] = None,
    *,
    method: str = "global",
    alpha: Optional[float] = None,
    search: str = "exact",
    alpha0: Optional[float] = None,
    backend: str = "auto",
    crown_base: Any = None,
    outliers: bool = False,
    threads: int = 0,
    max_points: Optional[int] = None,
    max_memory: Optional[int] = None,
    attribute: str = "tree_id",
    meshes_dir: Optional[Union[str, os.PathLike[str]]] = None,
    mesh_format: str = "ply",
    keep_meshes: bool = False,
) -> Tuple[
    str,
    List[str],
    List[Tuple[str, npt.NDArray[np.float64], npt.NDArray[np.uint32]]],
]: ...
