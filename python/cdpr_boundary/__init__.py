"""Exact controllable (wrench-closure) workspaces of cable-driven parallel robots.

The Python face of the `cdpr-boundary` Rust library: the same exact slices, meshes and pose tests
as the command line, with numpy arrays in and out, vectorised design sweeps that release the GIL,
and sweeps that run on a Dask cluster.

>>> import cdpr_boundary as c
>>> robot = c.Robot.builtin("kntu8")
>>> s = robot.slice(z=-0.05)
>>> round(s.area, 6)
0.350623
>>> outer, holes = s.regions[0]
>>> outer.shape[1], len(holes)
(2, 0)
>>> robot.pose([0.05, 0.02, -0.05])["wrench_closure"]
True

Errors raise `BadInputError` (a `ValueError`: the input cannot be used as given) or
`InternalError` (a `RuntimeError`: the tool caught itself wrong, a bug), the exit classes 2 and 3
of the command line, with the library's message.
"""

from __future__ import annotations

import json
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import BadInputError, FeasibleSlice, InternalError, Mesh, Slice, builtin_names

__all__ = [
    "Robot",
    "Slice",
    "FeasibleSlice",
    "Mesh",
    "BadInputError",
    "InternalError",
    "builtin_names",
    "slice_areas",
    "volumes",
    "batch",
    "run_requests",
    "sweep",
]
__version__ = _native.__version__

Angles = Union[None, float, Sequence[float]]


def _angles(orientation: Angles) -> Optional[List[float]]:
    if orientation is None:
        return None
    if np.ndim(orientation) == 0:
        return [float(orientation)]
    return [float(a) for a in np.asarray(orientation, dtype=np.float64).ravel()]


def _floats(v: Optional[Sequence[float]]) -> Optional[List[float]]:
    if v is None:
        return None
    return [float(a) for a in np.asarray(v, dtype=np.float64).ravel()]


class Robot:
    """A cable robot: a built-in, a robot file, or a dict as in a robot file.

    >>> r = Robot.from_dict({"name": "tri", "kind": "point-planar",
    ...                      "cables": [{"base": [0, 0]}, {"base": [1, 0]}, {"base": [0, 1]}]})
    >>> r.slice().area
    0.5
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_native.Robot"):
        self._native = native

    @staticmethod
    def builtin(name: str) -> "Robot":
        """A built-in robot (`builtin_names()` lists them)."""
        return Robot(_native.Robot.builtin(name))

    @staticmethod
    def load(path: str, bodies: Optional[str] = None, cable_set: Optional[str] = None) -> "Robot":
        """A robot file: TOML, JSON, or a CASPR model's NAME_cables.xml (bodies beside it)."""
        return Robot(_native.Robot.load(str(path), bodies and str(bodies), cable_set))

    @staticmethod
    def from_dict(d: Dict[str, Any]) -> "Robot":
        """A robot from a dict with a robot file's fields (name, kind, bounds, cables)."""
        return Robot(_native.Robot.from_json(json.dumps(d)))

    def to_dict(self) -> Dict[str, Any]:
        """The robot as a robot file's fields."""
        return json.loads(self._native.to_json())

    def to_toml(self) -> str:
        """The robot as this project's TOML robot file."""
        return self._native.to_toml()

    @property
    def name(self) -> str:
        return self._native.name

    @property
    def kind(self) -> str:
        """`spatial`, `planar`, `point-spatial` or `point-planar`."""
        return self._native.kind

    @property
    def cable_count(self) -> int:
        return self._native.cable_count

    @property
    def dof(self) -> int:
        return self._native.dof

    @property
    def fingerprint(self) -> str:
        """A hash of the geometry, as in the command line's JSON files."""
        return self._native.fingerprint

    def pose(self, position: Sequence[float], orientation: Angles = None,
             wrench: Optional[Sequence[float]] = None,
             feasible: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
        """One pose: rank, wrench closure and its LP margin, the sign test, T*, tensions (the
        document `cdpr-boundary pose --json` prints).

        With `feasible` (a dict: force_min, force_max, wrenches, wrench_box, payload, com), the
        capacity margin instead: margin (N), feasible, the binding facet, the worst wrench and its
        tensions, and the LP's verdict (`pose --feasible --json`)."""
        if feasible is not None:
            if wrench is not None:
                feasible = dict(feasible, wrenches=[_floats(wrench)] + list(feasible.get("wrenches", [])))
            return json.loads(self._native.feasible_pose_json(
                _floats(position), json.dumps(feasible), _angles(orientation)))
        return json.loads(self._native.pose_json(_floats(position), _angles(orientation), _floats(wrench)))

    def slice(self, *, x: Optional[float] = None, y: Optional[float] = None, z: Optional[float] = None,
              orientation: Angles = None, bounds: Optional[Sequence[float]] = None,
              tolerance: Optional[float] = None,
              feasible: Optional[Dict[str, Any]] = None) -> Union[Slice, FeasibleSlice]:
        """The exact workspace in a plane (spatial: one of x, y, z; planar and point-planar: none).

        `orientation` in degrees: (a, b, g) with R = Rz(g) Ry(b) Rx(a), or phi for planar robots.
        `bounds` (min0, max0, min1, max1) in the two free axes; `tolerance` in metres.

        With `feasible` (a dict: force_min, force_max, wrenches, wrench_box, payload, com,
        resolution), the wrench-feasible workspace instead: a `FeasibleSlice` (area, regions,
        facets, contains, json, svg), as `cdpr-boundary slice --feasible` computes it."""
        if feasible is not None:
            return self._native.feasible_slice(json.dumps(feasible), x=x, y=y, z=z,
                                               orientation=_angles(orientation),
                                               bounds=_floats(bounds), tolerance=tolerance)
        return self._native.slice(x=x, y=y, z=z, orientation=_angles(orientation),
                                  bounds=_floats(bounds), tolerance=tolerance)

    def mesh(self, *, orientation: Angles = None, bounds: Optional[Sequence[float]] = None,
             tolerance: Optional[float] = None) -> Mesh:
        """The constant-orientation workspace in 3-D as a closed mesh (spatial kinds)."""
        return self._native.mesh(orientation=_angles(orientation), bounds=_floats(bounds),
                                 tolerance=tolerance)

    def __reduce__(self):
        # Pickles (for Dask and multiprocessing) as its robot file.
        return (Robot.from_dict, (self.to_dict(),))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Robot) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(self.fingerprint)

    def __repr__(self) -> str:
        return repr(self._native)


def _designs(bases: Any, platforms: Any) -> Tuple[np.ndarray, List[int], Optional[np.ndarray], Optional[List[int]]]:
    # Aligned, C-ordered float64 whatever arrives (Dask's pickled buffers can be misaligned).
    b = np.require(bases, dtype=np.float64, requirements=["C", "A"])
    if platforms is None:
        return b.reshape(-1), list(b.shape), None, None
    p = np.require(platforms, dtype=np.float64, requirements=["C", "A"])
    return b.reshape(-1), list(b.shape), p.reshape(-1), list(p.shape)


def slice_areas(bases: Any, platforms: Any = None, *, x: Optional[float] = None,
                y: Optional[float] = None, z: Optional[float] = None, orientation: Angles = None,
                bounds: Optional[Sequence[float]] = None,
                tolerance: Optional[float] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Slice areas of k designs at once, without the GIL.

    `bases` float [k, m, 3] (spatial) or [k, m, 2] (planar) anchors; `platforms` [m, d] (shared)
    or [k, m, d] attachments, or None for point masses. Returns `(areas, status)`: float64 areas
    (NaN where a design fails) and int8 status codes (0 ok, 2 bad input, 3 internal), so that one
    bad design does not stop a sweep.

    >>> import numpy as np
    >>> tri = np.array([[[0, 0], [1, 0], [0, 1]], [[0, 0], [2, 0], [0, 2]]])
    >>> areas, status = slice_areas(tri, bounds=[0, 2, 0, 2])
    >>> areas.tolist(), status.tolist()
    ([0.5, 2.0], [0, 0])
    """
    b, bs, p, ps = _designs(bases, platforms)
    return _native.slice_areas(b, bs, p, ps, x=x, y=y, z=z, orientation=_angles(orientation),
                               bounds=_floats(bounds), tolerance=tolerance)


def volumes(bases: Any, platforms: Any = None, *, orientation: Angles = None,
            bounds: Optional[Sequence[float]] = None,
            tolerance: Optional[float] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Workspace volumes of k spatial designs (closed meshes), as `slice_areas`."""
    b, bs, p, ps = _designs(bases, platforms)
    return _native.volumes(b, bs, p, ps, orientation=_angles(orientation), bounds=_floats(bounds),
                           tolerance=tolerance)


def batch(lines: str, jobs: int = 1) -> str:
    """JSON-lines requests answered as `cdpr-boundary batch` answers them (same bytes)."""
    return _native.batch(lines, jobs)


def _robot_dict(design: Union[Robot, str, Dict[str, Any]]) -> Union[str, Dict[str, Any]]:
    if isinstance(design, Robot):
        return design.to_dict()
    return design


def _answer_text(lines: List[str]) -> str:
    # What a worker returns: the answers' JSON lines as one string, which pickles several times
    # faster than the parsed dictionaries; the client parses them.
    return _native.batch("\n".join(lines) + "\n", 1)


def _parse(text: str) -> List[Dict[str, Any]]:
    return [json.loads(line) for line in text.splitlines()]


def _answer(lines: List[str]) -> List[Dict[str, Any]]:
    return _parse(_answer_text(lines))


def _request_lines(designs: Sequence[Any], request: Dict[str, Any]) -> List[str]:
    lines = []
    for i, d in enumerate(designs):
        req = {"id": i, "robot": _robot_dict(d)}
        req.update(request)
        lines.append(json.dumps(req))
    return lines


def run_requests(designs: Sequence[Any], request: Dict[str, Any]) -> List[Dict[str, Any]]:
    """The serial run of `sweep`: every design (a Robot, a robot dict, a name or a file) with one
    request (`{"slice": {...}}`, `{"mesh": {...}}` or `{"pose": {...}}`, as in `batch`)."""
    return _answer(_request_lines(designs, request))


def sweep(designs: Sequence[Any], request: Dict[str, Any], client: Any = None,
          chunk: int = 50) -> List[Dict[str, Any]]:
    """Maps `request` over `designs` in chunks on a `dask.distributed` client (a local cluster of
    one worker process per core when `client` is None) and returns the answers in input order,
    equal to `run_requests(designs, request)`: each `{"id", "line", "status", "result" | "error"}`.

    >>> answers = sweep([Robot.builtin("kntu8")], {"slice": {"z": -0.05}})  # doctest: +SKIP
    """
    lines = _request_lines(designs, request)
    chunks = [lines[i:i + max(1, chunk)] for i in range(0, len(lines), max(1, chunk))]
    own = None
    if client is None:
        from dask.distributed import Client, LocalCluster
        import os

        cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        own = (cluster, Client(cluster))
        client = own[1]
    try:
        futures = client.map(_answer_text, chunks, pure=False)
        parts = client.gather(futures)
    finally:
        if own is not None:
            own[1].close()
            own[0].close()
    answers = [a for part in parts for a in _parse(part)]
    # Line numbers are per chunk in the workers: renumber as one run.
    for i, a in enumerate(answers):
        a["line"] = i + 1
    return answers
