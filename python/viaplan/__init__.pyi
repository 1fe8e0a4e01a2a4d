import os
"""Type stubs of viaplan (the Rust extension `viaplan._viaplan`)."""

from os import PathLike
from typing import Any, Iterable, Literal, Optional, Sequence, Union

Point = Union[tuple[float, float], Sequence[float], Any]
Ring = Union[Sequence[Point], Any]
Status = Literal[
    "ok",
    "start_not_free",
    "goal_not_free",
    "no_path",
    "start_heading_blocked",
    "goal_heading_unreachable",
    "curve_blocked",
]
Direction = Literal["forward", "reverse", "mixed"]

STATUSES: tuple[Status, ...]

class MapError(ValueError):
    """A map that cannot be used; the message names every problem."""

class Map:
    """A validated map."""

    def __init__(
        self,
        boundary: Optional[Ring] = None,
        obstacles: Optional[Iterable[Union[Ring, dict[str, Any], Any]]] = None,
        roads: Optional[Iterable[Union[Ring, dict[str, Any]]]] = None,
        vehicle: Optional[dict[str, Any]] = None,
        queries: Optional[Iterable[tuple[Point, Point]]] = None,
    ) -> None: ...
    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> "Map": ...
    @staticmethod
    def from_json(text: str) -> "Map": ...
    def to_json(self) -> str: ...
    @property
    def obstacle_count(self) -> int: ...
    @property
    def road_count(self) -> int: ...
    @property
    def queries(self) -> list[tuple[tuple[float, float], tuple[float, float]]]: ...

class Result:
    """One plan."""

    @property
    def status(self) -> Status: ...
    @property
    def ok(self) -> bool: ...
    @property
    def length(self) -> Optional[float]: ...
    @property
    def cost(self) -> Optional[float]: ...
    @property
    def via_points(self) -> Any:
        """An (N, 2) numpy array (a list of (x, y) without numpy)."""
    @property
    def legs(self) -> list[dict[str, Any]]: ...
    @property
    def segments(self) -> list[dict[str, Any]]: ...
    @property
    def poses(self) -> list[tuple[float, float, float, str]]: ...
    @property
    def cusps(self) -> list[tuple[float, float]]: ...
    @property
    def expanded(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def note(self) -> Optional[str]: ...

class Planner:
    """A planner prepared once for a map."""

    def __init__(
        self,
        map: Map,
        planner: Optional[Literal["obstacle", "roads", "merged", "car"]] = None,
        *,
        off_road_factor: float = ...,
        scaling_width: Optional[float] = ...,
        max_off_road_leg: Optional[float] = ...,
        node_joins: bool = ...,
        critical_angle: Optional[float] = ...,
        leave_obstacles: bool = ...,
        memory_limit: Optional[int] = ...,
        visibility: Literal["auto", "precomputed", "on_demand"] = ...,
        pose_step: float = ...,
        cusp_cost: float = ...,
        reverse_factor: float = ...,
        index: bool = ...,
        index_memory: Optional[int] = ...,
    ) -> None: ...
    def save(self, path: str | os.PathLike[str]) -> None:
        """Saves the prepared planner and its map (a versioned, checksummed `.vpp` file)."""
    @staticmethod
    def load(path: str | os.PathLike[str]) -> "Planner":
        """Loads a saved planner without preparing again; MapError says what is wrong with a bad file."""
    @property
    def map(self) -> Map: ...
    @property
    def name(self) -> str: ...
    @property
    def prepare_seconds(self) -> float: ...
    def plan(
        self,
        start: Point,
        goal: Point,
        start_heading: Optional[float] = None,
        goal_heading: Optional[float] = None,
        direction: Direction = "forward",
    ) -> Result: ...
    def plan_many(self, starts: Any, goals: Any, direction: Direction = "forward") -> list[Result]: ...
    def matrix(
        self, sources: Any, targets: Any
    ) -> tuple[list[list[Optional[float]]], list[list[Optional[float]]]]:
        """(lengths, costs) from every source to every target; None where there is no path."""
