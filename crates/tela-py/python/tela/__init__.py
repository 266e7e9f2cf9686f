"""tela: mass-spring cloth with robust collision against spheres, capsules,
planes and boxes, from Python.

    import tela
    sim = tela.Simulation("slope", backend="cpu", precision="f64")
    sim.step(100)                  # 100 frames, GIL released, Ctrl-C between frames
    x = sim.positions()            # (n, 3) float64, m
    print(sim.metrics()["kinetic_j"])

Units are SI throughout (m, kg, s), as in scene files; every scene key is
documented with its unit and default in crates/tela/src/scene.rs.
``tela.sweep`` runs a grid of scene variations on every core, or on a Ray
cluster with ``engine="ray"``.
"""

from ._tela import (
    METRICS,
    Collider,
    Colliders,
    SceneError,
    Simulation,
    SolverError,
    State,
    presets,
    validate,
)
from .sweep import sweep

__all__ = [
    "METRICS",
    "Collider",
    "Colliders",
    "SceneError",
    "Simulation",
    "SolverError",
    "State",
    "presets",
    "sweep",
    "validate",
]
