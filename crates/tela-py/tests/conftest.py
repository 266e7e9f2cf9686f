"""Shared fixtures: the `tela` binary the Python results are checked against,
and a small scene that runs 200 frames in well under a second."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]

# The slope preset shrunk to a 6 x 6 cloth and 10 substeps a frame: 200 frames
# are 2,000 RK4 steps, the cloth lands, slides and rubs the floor (friction 0.2).
SMALL_SLOPE = """
name = "small-slope"
[cloth]
nx = 6
ny = 6
width_m = 0.3
height_m = 0.3
mass_kg = 0.1
origin_m = [-0.15, 0.01, -0.15]
[springs.structural]
enabled = true
k_n_per_m = 500.0
c_ns_per_m = 0.2
[springs.shear]
enabled = true
k_n_per_m = 200.0
c_ns_per_m = 0.1
[solver]
integrator = "rk4"
dt_s = 1e-4
substeps = 10
frames = 200
gravity_m_s2 = [3.354071838544669, -9.215236639630128, 0.0]
[[collider]]
name = "floor"
shape = "plane"
point_m = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
friction = 0.2
[[collider]]
name = "bump"
shape = "sphere"
center_m = [0.1, -0.02, 0.0]
radius_m = 0.05
"""


@pytest.fixture(scope="session")
def tela_bin() -> pathlib.Path:
    """The CLI of this checkout (TELA_BIN, else target/release/tela)."""
    path = pathlib.Path(os.environ.get("TELA_BIN", ROOT / "target" / "release" / "tela"))
    assert path.exists(), f"{path} not found: build it with `cargo build --release -p tela-cli` (or set TELA_BIN)"
    return path


@pytest.fixture()
def small_slope(tmp_path) -> pathlib.Path:
    path = tmp_path / "small-slope.toml"
    path.write_text(SMALL_SLOPE)
    return path


def tela_run(tela_bin, scene, out, *args):
    """`tela run SCENE --out OUT ARGS`, checked."""
    cmd = [str(tela_bin), "run", str(scene), "--out", str(out), *map(str, args)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, f"{' '.join(cmd)} failed:\n{done.stderr}"
    return done
