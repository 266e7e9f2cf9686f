"""The workload `tela bench` times, for the peer engines: tela's paper-static
scene at N x N (a mass-spring cloth, structural and shear springs with axis
damping, RK4, the paper's ray-sphere response on a static sphere with the
radius offset), read from the scene file and built as tela's `Fabric` builds
it (crates/tela/src/fabric.rs, docs/physics.md §1-5).

A peer keeps the plain f32 state a user of that engine would write (tela keeps
two-float f32 and decides contacts in f64): `reference_gap` measures how far
that puts it from tela's f64 run, so that a speed figure is known to be of the
same physics.
"""

import json
import math
import os
import re
import subprocess
import tempfile
import time
import tomllib
from dataclasses import dataclass

import numpy as np


ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENE = os.path.join(ROOT, "scenes", "paper-static.toml")


@dataclass
class Cloth:
    nx: int
    ny: int
    dt: float
    steps_per_frame: int
    gravity: tuple
    # (di, dj, rest, k, c) for every family, in tela's order.
    families: list
    positions: np.ndarray  # (n, 3) float64
    inv_mass: np.ndarray  # (n,) float64, 0 for pins
    free: np.ndarray  # (n,) 1 for free points, 0 for pins
    center: tuple
    big_r: float  # collision radius r + o

    @property
    def points(self):
        return self.nx * self.ny

    def stencil(self):
        """Every spring a point takes part in, as (di, dj, rest, k, c) from it
        to its partner: each family forwards and backwards, so that a point
        gathers its force without scatter or atomics."""
        out = []
        for di, dj, rest, k, c in self.families:
            out.append((di, dj, rest, k, c))
            out.append((-di, -dj, rest, k, c))
        return out


def scene_text(n, dt=None):
    """paper-static's file at n x n (and `dt`, if given), for `tela`: the
    scene's own lines rewritten, each found exactly once."""
    with open(SCENE) as f:
        text = f.read()
    for key, val in (("nx", n), ("ny", n), ("dt_s", None if dt is None else repr(dt))):
        if val is not None:
            text, found = re.subn(rf"^{key} = .*$", f"{key} = {val}", text, count=1, flags=re.M)
            assert found == 1, f"no `{key} = ` line in {SCENE}"
    return text


def load(n, dt=None):
    """paper-static at n x n; `dt` replaces the scene's (tela bench's stable dt)."""
    with open(SCENE, "rb") as f:
        s = tomllib.load(f)
    c = s["cloth"]
    nx = ny = n
    dx = c["width_m"] / (nx - 1)
    dy = c["height_m"] / (ny - 1)
    scale = c.get("rest_length_scale", 1.0)
    lx, ly, diag = dx * scale, dy * scale, math.hypot(dx, dy) * scale
    fams = []
    sp = s["springs"]
    for kind, dirs in (
        ("structural", [(1, 0, lx), (0, 1, ly)]),
        ("shear", [(1, 1, diag), (-1, 1, diag)]),
        ("bend", [(2, 0, 2 * lx), (0, 2, 2 * ly)]),
    ):
        p = sp.get(kind, {})
        if p.get("enabled", False):
            fams += [(di, dj, r, p["k_n_per_m"], p["c_ns_per_m"]) for di, dj, r in dirs]
    pts = nx * ny
    m = c["mass_kg"] / pts
    inv = np.full(pts, 1.0 / m)
    for i, j in c["pins"]:
        i = i % nx
        j = j % ny
        inv[j * nx + i] = 0.0
    o = c["origin_m"]
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny))
    ii, jj = ii.ravel().astype(float), jj.ravel().astype(float)
    assert c["plane"] == "xz", "paper-static lies in the xz plane"
    pos = np.stack([o[0] + ii * dx, np.full(pts, o[1]), o[2] + jj * dy], axis=1)
    sph = s["sphere"]
    r = sph["radius_m"]
    offset = math.sqrt(r * r + 0.5 * lx * lx) - r if s["collision"].get("radius_offset", True) else 0.0
    assert s["collision"]["response"] == "ray-sphere", "the peers implement ray-sphere"
    return Cloth(
        nx=nx,
        ny=ny,
        dt=dt if dt is not None else s["solver"]["dt_s"],
        steps_per_frame=s["solver"]["substeps"],
        gravity=tuple(s["solver"]["gravity_m_s2"]),
        families=fams,
        positions=pos,
        inv_mass=inv,
        free=(inv > 0).astype(float),
        center=tuple(sph["center_m"]),
        big_r=r + offset,
    )


def tela_positions(tela, n, frames, dt):
    """tela's f64 positions after `frames` frames of paper-static at n x n."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "scene.toml")
        with open(path, "w") as f:
            f.write(scene_text(n, dt))
        out = os.path.join(tmp, "out")
        cmd = [tela, "run", path, "--frames", str(frames), "--precision", "f64", "--out", out, "--force"]
        subprocess.run(cmd, check=True, capture_output=True)
        with open(os.path.join(out, "run.json")) as f:
            run = json.load(f)
        verts = []
        with open(os.path.join(out, "final.obj")) as f:
            for line in f:
                if line.startswith("v "):
                    verts.append([float(x) for x in line.split()[1:4]])
    assert run["scene"]["cloth"]["nx"] == n and run["scene"]["solver"]["dt_s"] == dt, "tela ran another scene"
    return np.array(verts)


def reference_gap(tela, peer_run, cloth, frames):
    """Largest distance (m) between a peer's positions and tela's f64 run."""
    ref = tela_positions(tela, cloth.nx, frames, cloth.dt)
    got = peer_run(frames * cloth.steps_per_frame)
    return float(np.max(np.linalg.norm(got - ref, axis=1)))


def time_steps(step, sync, seconds, runs):
    """Median steps/s of `runs` timed runs, each of as many steps as fill
    `seconds` (sized by a probe); `step(k)` runs k steps, `sync()` waits."""
    step(20)  # compile and warm up
    sync()
    t = time.perf_counter()
    step(20)
    sync()
    per = (time.perf_counter() - t) / 20
    steps = max(1, int(seconds / per))
    rates = []
    for _ in range(runs):
        t = time.perf_counter()
        step(steps)
        sync()
        rates.append(steps / (time.perf_counter() - t))
    rates.sort()
    return {"steps_per_s": rates[len(rates) // 2], "min": rates[0], "max": rates[-1], "steps_per_run": steps}
