"""tela.sweep: every combination, failures as rows, the same rows locally and on Ray."""

import numpy as np
import pytest

import tela
import math
import pathlib

from conftest import SMALL_SLOPE

GRID = {"collider.0.friction": [0.0, 0.2, 0.5, -1.0], "solver.dt_s": [1e-4, 2e-2]}
FRAMES = 60
# Lowered to 2 mm above the floor: it lands within 20 frames and slides for the rest.
SCENE = SMALL_SLOPE.replace("origin_m = [-0.15, 0.01, -0.15]", "origin_m = [-0.15, 0.002, -0.15]")
assert SCENE != SMALL_SLOPE
METRICS = ["kinetic_j", "max_strain", "max_point_depth_m"]


def mean_x(sim):
    """The cloth's mean x in m (how far it slid down the slope)."""
    return float(sim.positions()[:, 0].mean())


def check_rows(rows):
    assert len(rows) == 8
    assert [(r["collider.0.friction"], r["solver.dt_s"]) for r in rows] == [
        (mu, dt) for mu in GRID["collider.0.friction"] for dt in GRID["solver.dt_s"]
    ]
    for r in rows:
        assert set(r) == {*GRID, *METRICS, "mean_x", "frames", "error"}
        if r["collider.0.friction"] < 0:
            # A bad value: the scene's own message, with its key.
            assert r["error"].startswith("SceneError") and "collider[0].friction" in r["error"], r["error"]
            assert r["frames"] == 0 and r["kinetic_j"] is None
        elif r["solver.dt_s"] == 2e-2:
            # Forced past the stability limit: a blow-up, reported at its frame.
            assert r["error"].startswith("SolverError") and "blew up" in r["error"], r["error"]
            assert 0 < r["frames"] <= FRAMES
        else:
            assert r["error"] is None and r["frames"] == FRAMES
    ok = {r["collider.0.friction"]: r["mean_x"] for r in rows if r["error"] is None}
    # Friction holds the cloth back: mu = 0.5 > tan 20 deg barely moves it.
    assert ok[0.0] > ok[0.2] > ok[0.5]


def same(rows):
    """Rows with NaN (a blown-up run's figures) made comparable."""
    return [{k: "nan" if isinstance(v, float) and math.isnan(v) else v for k, v in r.items()} for r in rows]


def run(engine, **kw):
    return tela.sweep(
        SCENE, GRID, frames=FRAMES, metrics=[*METRICS, mean_x], engine=engine, force=True, as_frame=False, **kw
    )


@pytest.fixture(scope="module")
def local_rows():
    return run("local", workers=2)


def test_local_sweep_runs_every_combination(local_rows):
    check_rows(local_rows)


def test_a_row_is_the_run_it_names(local_rows):
    scene = tela.validate(SCENE)
    scene["collider"][0]["friction"] = 0.2
    sim = tela.Simulation(scene)
    sim.step(FRAMES)
    row = next(r for r in local_rows if r["collider.0.friction"] == 0.2 and r["solver.dt_s"] == 1e-4)
    assert row["kinetic_j"] == sim.metrics()["kinetic_j"] and row["mean_x"] == mean_x(sim)


def test_in_process_equals_worker_processes(local_rows):
    assert same(run("local", workers=1)) == same(local_rows)


def test_dataframe_when_pandas_is_there():
    pandas = pytest.importorskip("pandas")
    df = tela.sweep(SCENE, {"collider.0.friction": [0.1, 0.3]}, frames=5, metrics=["kinetic_j"], workers=1)
    assert isinstance(df, pandas.DataFrame)
    assert list(df.columns) == ["collider.0.friction", "kinetic_j", "frames", "error"]
    assert np.all(df["frames"] == 5)


def test_bad_grid_key_is_a_row():
    rows = tela.sweep(SCENE, {"collider.7.friction": [0.1], "cloth.nxx": [3]}, frames=2, workers=1, as_frame=False)
    assert "collider.7" in rows[0]["error"] and "indexes a list of 2" in rows[0]["error"]


def test_ray_gives_the_local_rows(local_rows):
    import ray  # scripts/setup.sh installs it: the real engine, a real local cluster

    # The workers import this module (for mean_x) from here, as a user's would from their project.
    here = {"env_vars": {"PYTHONPATH": str(pathlib.Path(__file__).parent)}}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env=here)
    try:
        assert same(run("ray")) == same(local_rows)
    finally:
        ray.shutdown()
