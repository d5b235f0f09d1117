"""Type stubs of the native module (PyO3); the package `cdpr_boundary` wraps it."""

from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class BadInputError(ValueError):
    """The input cannot be used as given (exit class 2)."""

class InternalError(RuntimeError):
    """The tool caught itself wrong or a solver failed (exit class 3; a bug)."""

class Robot:
    @staticmethod
    def builtin(name: str) -> Robot: ...
    @staticmethod
    def load(path: str, bodies: Optional[str] = None, cable_set: Optional[str] = None) -> Robot: ...
    @staticmethod
    def from_json(text: str) -> Robot: ...
    def to_json(self) -> str: ...
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def cable_count(self) -> int: ...
    @property
    def dof(self) -> int: ...
    @property
    def fingerprint(self) -> str: ...
    def pose_json(self, position: List[float], orientation: Optional[List[float]] = None,
                  wrench: Optional[List[float]] = None) -> str: ...
    def slice(self, *, x: Optional[float] = None, y: Optional[float] = None,
              z: Optional[float] = None, orientation: Optional[List[float]] = None,
              bounds: Optional[List[float]] = None, tolerance: Optional[float] = None) -> Slice: ...
    def mesh(self, *, orientation: Optional[List[float]] = None,
             bounds: Optional[List[float]] = None, tolerance: Optional[float] = None) -> Mesh: ...

class Slice:
    """An exact slice of the workspace."""
    @property
    def area(self) -> float:
        """The workspace's area in the slice, m^2."""
    @property
    def regions(self) -> List[Tuple[npt.NDArray[np.float64], List[npt.NDArray[np.float64]]]]:
        """Per region: its outer boundary (k x 2, counter-clockwise) and its holes (clockwise)."""
    @property
    def axes(self) -> Tuple[str, str]: ...
    @property
    def bounds(self) -> Tuple[Tuple[float, float], Tuple[float, float]]: ...
    @property
    def tolerance(self) -> float: ...
    def contains(self, u: float, v: float) -> bool: ...
    def json(self, pretty: bool = False) -> str:
        """The slice's JSON, the same bytes as `cdpr-boundary slice` writes."""
    def svg(self) -> str: ...

class Mesh:
    """A closed mesh of the 3-D workspace."""
    @property
    def volume(self) -> float: ...
    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """k x 3 positions, metres."""
    @property
    def faces(self) -> npt.NDArray[np.uint32]:
        """t x 3 vertex indices, counter-clockwise seen from outside."""
    @property
    def labels(self) -> npt.NDArray[np.int32]:
        """Per triangle: the minor's index, or -1 ... -6 for the box faces."""
    def write_stl(self, path: str) -> None: ...
    def json(self, pretty: bool = False) -> str: ...

def slice_areas(bases: npt.NDArray[np.float64], shape: List[int],
                platforms: Optional[npt.NDArray[np.float64]] = None,
                platform_shape: Optional[List[int]] = None, *, x: Optional[float] = None,
                y: Optional[float] = None, z: Optional[float] = None,
                orientation: Optional[List[float]] = None, bounds: Optional[List[float]] = None,
                tolerance: Optional[float] = None) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int8]]: ...
def volumes(bases: npt.NDArray[np.float64], shape: List[int],
            platforms: Optional[npt.NDArray[np.float64]] = None,
            platform_shape: Optional[List[int]] = None, *,
            orientation: Optional[List[float]] = None, bounds: Optional[List[float]] = None,
            tolerance: Optional[float] = None) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int8]]: ...
def batch(lines: str, jobs: int = 1) -> str: ...
def builtin_names() -> List[str]: ...
