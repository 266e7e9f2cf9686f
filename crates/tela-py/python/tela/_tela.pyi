"""Type stubs of tela's native module (crates/tela-py/src). Units: m, kg, s."""

from os import PathLike
from typing import Any, Dict, Iterator, List, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

SceneLike = Union[str, "PathLike[str]", Mapping[str, Any]]
"""A preset name, a path to a scene file, TOML text, or a dict with a scene file's keys."""

METRICS: List[str]
"""metrics.csv's columns, the keys of ``Simulation.metrics()``."""

class SceneError(Exception):
    """A scene or an input that cannot be used; the message (the CLI's) names the key and the fix."""

class SolverError(Exception):
    """A failure while stepping (a blow-up, a lost GPU device); the message names the frame and the fix."""

def presets() -> List[str]:
    """The names of the presets shipped with tela."""

def validate(scene: SceneLike, force: bool = False) -> Dict[str, Any]:
    """The scene resolved (every default filled in) as a dict; SceneError if it is not valid.
    An unstable ``solver.dt_s`` is refused unless ``force``."""

class State:
    """A simulation's whole state, exactly; picklable (its bytes are a tela checkpoint)."""

    def __init__(self, data: bytes) -> None: ...
    @property
    def frame(self) -> int:
        """Frames completed."""
    @property
    def time_s(self) -> float:
        """Simulated time in s."""
    @property
    def digest(self) -> str:
        """FNV-1a 64 of the bits of every position and velocity, hex (run.json's ``state_digest``)."""
    @property
    def scene_name(self) -> str: ...
    def __bytes__(self) -> bytes: ...
    def __eq__(self, other: object) -> bool: ...

class Collider:
    """One collider of a simulation; setting a property applies from the coming frame on."""

    @property
    def index(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def shape(self) -> Literal["sphere", "capsule", "plane", "box"]: ...
    @property
    def motion(self) -> Literal["static", "lerp", "keyframes"]: ...
    @property
    def position(self) -> List[float]:
        """Reference point in m (sphere/box centre, capsule midpoint, plane point)."""
    @position.setter
    def position(self, p: Sequence[float]) -> None: ...
    @property
    def rotation(self) -> List[float]:
        """Unit quaternion [x, y, z, w]; settable unless keyframed."""
    @rotation.setter
    def rotation(self, q: Sequence[float]) -> None: ...
    @property
    def response(self) -> Literal["project", "reflect", "ray-sphere"]: ...
    @response.setter
    def response(self, r: str) -> None: ...
    @property
    def friction(self) -> float:
        """Coulomb mu >= 0."""
    @friction.setter
    def friction(self, mu: float) -> None: ...
    @property
    def restitution(self) -> float:
        """e in [0, 1]."""
    @restitution.setter
    def restitution(self, e: float) -> None: ...
    @property
    def radius_offset_m(self) -> float:
        """The collision surface's offset o in m."""

class Colliders:
    """The simulation's colliders in the scene's order (the legacy [sphere] first)."""

    def __len__(self) -> int: ...
    def __getitem__(self, k: int) -> Collider: ...
    def __iter__(self) -> Iterator[Collider]: ...

class Simulation:
    """One scene on one backend (``"cpu"`` or ``"gpu"``) in ``"f32"`` (two-float) or ``"f64"`` (CPU only)."""

    def __init__(
        self,
        scene: SceneLike,
        backend: Literal["cpu", "gpu"] = "cpu",
        precision: Literal["f32", "f64"] = "f32",
        *,
        force: bool = False,
        threads: Optional[int] = None,
    ) -> None: ...
    def step(self, frames: int = 1) -> None:
        """Advances ``frames`` frames (each solver.substeps steps of solver.dt_s s), the GIL released;
        Ctrl-C stops between frames (KeyboardInterrupt); SolverError on a blow-up."""
    @property
    def frame(self) -> int:
        """Frames completed."""
    @property
    def time_s(self) -> float:
        """Simulated time in s."""
    @property
    def points(self) -> int:
        """Mass points."""
    @property
    def name(self) -> str: ...
    @property
    def scene(self) -> Dict[str, Any]:
        """The resolved scene, as ``validate`` gives it."""
    @property
    def colliders(self) -> Colliders: ...
    def info(self) -> Dict[str, Any]: ...
    def positions(self) -> npt.NDArray[np.float64]:
        """(n, 3) positions in m."""
    def velocities(self) -> npt.NDArray[np.float64]:
        """(n, 3) velocities in m/s."""
    def set_positions(self, positions: npt.ArrayLike) -> None:
        """From an (n, 3) array of finite numbers, in m; SceneError otherwise."""
    def set_velocities(self, velocities: npt.ArrayLike) -> None:
        """From an (n, 3) array of finite numbers, in m/s; SceneError otherwise."""
    def state(self) -> State: ...
    def set_state(self, state: State) -> None: ...
    def reset(self) -> None: ...
    def metrics(self) -> Dict[str, Union[int, float]]:
        """metrics.csv's columns (``METRICS``) for the current state: depths in m, energies in J."""
    def record(self, path: Union[str, "PathLike[str]"], frames: int, every: int = 1) -> Dict[str, Any]:
        """Steps ``frames`` frames into an animation file: ``.usda`` (USD) or ``.glb`` (glTF), the current
        state first, then every ``every``-th frame, streamed to disk; GIL released, Ctrl-C between frames
        (the file still finished). Returns path, format, frames, first_frame, last_frame, bytes."""
    def triangles(self) -> npt.NDArray[np.int64]:
        """(m, 3) point indices, two triangles per grid cell."""
