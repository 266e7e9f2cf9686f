"""scripts/peers/cloth.py, the workload the peer engines are timed on, builds
the cloth tela builds: the same rest positions, pins, masses, springs and
collision radius as `tela info` and `tela.Simulation` give (only numpy is
needed here; Taichi and Warp are not)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import tela
from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts" / "peers"))
import cloth as workload  # noqa: E402


def springs_of(c):
    """Springs per family on the grid, as tela's `Family::count` counts them."""
    total = 0
    for di, dj, *_ in c.families:
        cols = c.nx - abs(di)
        rows = c.ny - dj
        total += max(cols, 0) * max(rows, 0)
    return total


@pytest.mark.parametrize("n", [32, 48])
def test_the_peers_cloth_is_telas(tela_bin, tmp_path, n):
    path = tmp_path / "scene.toml"
    path.write_text(workload.scene_text(n))
    info = json.loads(subprocess.run([str(tela_bin), "info", str(path)], check=True, capture_output=True).stdout)
    c = workload.load(n)

    assert (c.nx, c.ny) == (info["nx"], info["ny"])
    assert c.dt == info["dt_s"]
    assert c.steps_per_frame * c.dt == pytest.approx(info["frame_time_s"], rel=1e-12)
    assert springs_of(c) == info["springs"]["total"]
    assert int((c.inv_mass == 0).sum()) == info["pinned"]
    assert np.all(c.inv_mass[c.inv_mass > 0] == 1.0 / info["point_mass_kg"])
    sphere = tela.validate(str(path))["sphere"]
    assert c.big_r == pytest.approx(sphere["radius_m"] + info["radius_offset_m"], rel=0, abs=1e-15)
    assert c.center == tuple(sphere["center_m"])

    sim = tela.Simulation(str(path), precision="f64")
    assert np.array_equal(c.positions, sim.positions()), "rest positions differ"
    # Every point's springs: each family forwards and backwards, lengths at rest.
    rest = {(di, dj): r for di, dj, r, _, _ in c.stencil()}
    for (di, dj), r in rest.items():
        assert r == pytest.approx(math.hypot(di / (n - 1), dj / (n - 1)), rel=1e-12)
