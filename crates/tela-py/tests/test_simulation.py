"""tela.Simulation against the CLI, against itself, and against bad input."""

import json
import os
import math
import pickle
import signal
import threading
import time

import numpy as np
import pytest

import tela
from conftest import SMALL_SLOPE, tela_run


def obj_vertices(path):
    return [line.split()[1:] for line in path.read_text().splitlines() if line.startswith("v ")]


def obj_faces(path):
    return [[int(v.split("//")[0]) - 1 for v in line.split()[1:]] for line in path.read_text().splitlines() if line.startswith("f ")]


@pytest.mark.parametrize("backend,precision", [("cpu", "f64"), ("gpu", "f32")])
def test_200_frames_equal_tela_runs_final_obj(tela_bin, small_slope, tmp_path, backend, precision):
    out = tmp_path / "run"
    tela_run(tela_bin, small_slope, out, "--frames", 200, "--backend", backend, "--precision", precision)
    sim = tela.Simulation(small_slope, backend=backend, precision=precision)
    sim.step(200)
    assert sim.frame == 200
    # final.obj prints 9 decimals; run.json's digest holds every bit of the state.
    mine = [[f"{x:.9f}" for x in p] for p in sim.positions()]
    assert mine == obj_vertices(out / "final.obj")
    run = json.loads((out / "run.json").read_text())
    assert sim.state().digest == run["state_digest"]
    assert sim.triangles().tolist() == obj_faces(out / "final.obj")


def test_metrics_are_metrics_csv_row(tela_bin, small_slope, tmp_path):
    out = tmp_path / "run"
    tela_run(tela_bin, small_slope, out, "--frames", 30)
    sim = tela.Simulation(small_slope)
    sim.step(30)
    header, *rows = (out / "metrics.csv").read_text().splitlines()
    assert header.split(",") == tela.METRICS
    m = sim.metrics()
    assert list(m) == tela.METRICS
    # The CSV rounds; each value rounded as the CSV did must read as the same number.
    digits = {"time_s": ".9f", "kinetic_j": ".9e", "potential_j": ".9e"}
    for key, field in zip(tela.METRICS, rows[-1].split(",")):
        if isinstance(m[key], int):
            assert m[key] == int(field), key
        elif math.isnan(float(field)):
            # NaN: a figure this backend does not compute (max_face_depth_swept_m in f32).
            assert math.isnan(m[key]), key
        else:
            assert float(format(m[key], digits.get(key, ".6e"))) == float(field), key
    assert m["frame"] == 30 and m["points_inside"] >= 0


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_set_state_then_step_equals_an_uninterrupted_run(small_slope, precision):
    whole = tela.Simulation(small_slope, precision=precision)
    whole.step(200)
    first = tela.Simulation(small_slope, precision=precision)
    first.step(80)
    saved = pickle.loads(pickle.dumps(first.state()))
    assert saved == first.state() and saved.frame == 80
    second = tela.Simulation(small_slope, precision=precision)
    second.set_state(saved)
    assert (second.frame, second.time_s) == (80, first.time_s)
    second.step(120)
    assert np.array_equal(second.positions(), whole.positions())
    assert np.array_equal(second.velocities(), whole.velocities())
    assert second.state() == whole.state()
    assert tela.State(bytes(second.state())).digest == whole.state().digest


def test_set_positions_and_velocities_round_trip(small_slope):
    sim = tela.Simulation(small_slope, precision="f64")
    sim.step(3)
    p, v = sim.positions(), sim.velocities()
    assert p.shape == (36, 3) and p.dtype == np.float64 and v.shape == (36, 3)
    sim.set_positions(p + 0.25)
    sim.set_velocities(v * 0.5)
    assert np.array_equal(sim.positions(), p + 0.25)
    assert np.array_equal(sim.velocities(), v * 0.5)
    # f32 keeps a value as hi + lo: the value comes back to f32-pair accuracy (48 bits), not rounded to f32.
    lo = tela.Simulation(small_slope)
    target = np.full((36, 3), 0.1)
    lo.set_positions(target)
    assert np.all(np.abs(lo.positions() - 0.1) < 1e-14)
    assert np.all(lo.positions() != np.float32(0.1))


@pytest.mark.parametrize(
    "call,words",
    [
        (lambda s: s.set_positions(np.zeros((35, 3))), ["positions", "(35, 3)", "36 points"]),
        (lambda s: s.set_positions(np.zeros((36, 2))), ["positions", "(36, 2)"]),
        (lambda s: s.set_velocities(np.zeros(108)), ["velocities", "(108)"]),
        (lambda s: s.set_positions(np.where(np.eye(36, 3) > 0, np.nan, 0.0)), ["positions", "row 0, column 0", "NaN"]),
        (lambda s: s.set_velocities(np.full((36, 3), np.inf)), ["velocities", "inf"]),
        (lambda s: s.set_positions([["a", "b", "c"]] * 36), ["positions", "float64"]),
        (lambda s: setattr(s.colliders[0], "friction", -1.0), ["collider[0].friction"]),
        (lambda s: setattr(s.colliders[1], "restitution", 2.0), ["collider[1].restitution"]),
        (lambda s: setattr(s.colliders[0], "response", "ray-sphere"), ["collider[0].response", "spheres only"]),
        (lambda s: setattr(s.colliders[0], "response", "bounce"), ["collider[0].response", "bounce"]),
        (lambda s: setattr(s.colliders[1], "position", [0.0, float("nan"), 0.0]), ["collider[1].position"]),
    ],
)
def test_bad_arrays_and_settings_raise_scene_error_naming_the_key(small_slope, call, words):
    sim = tela.Simulation(small_slope)
    with pytest.raises(tela.SceneError) as e:
        call(sim)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


@pytest.mark.parametrize(
    "scene,words",
    [
        ({"cloth": {"nxx": 4}}, ["nxx", "unknown field"]),
        ({"cloth": {"nx": 1, "ny": 1}}, ["cloth.nx"]),
        ({"solver": {"dt_s": float("nan")}}, ["solver.dt_s"]),
        ({"collider": [{"shape": "plane", "point_m": [0, 0, 0], "normal": [0, 0, 0]}]}, ["collider[0].normal"]),
        ({"solver": {"dt_s": 1e-2}}, ["solver.dt_s", "stable", "force=True"]),
        ("no-such-preset", ["no-such-preset", "slope"]),
        ("[cloth]\nnx = 'four'\n", ["nx"]),
    ],
)
def test_bad_scenes_raise_scene_error_naming_the_key(scene, words):
    with pytest.raises(tela.SceneError) as e:
        tela.Simulation(scene)
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    with pytest.raises(tela.SceneError):
        tela.validate(scene)


@pytest.mark.parametrize(
    "kwargs,word", [({"backend": "tpu"}, "backend"), ({"precision": "f16"}, "precision"), ({"backend": "gpu", "precision": "f64"}, "precision")]
)
def test_bad_backend_or_precision(kwargs, word):
    with pytest.raises(tela.SceneError, match=word):
        tela.Simulation("slope", **kwargs)


def test_scene_forms_agree(small_slope):
    """A path, its TOML text and validate's dict are the same scene."""
    sims = [tela.Simulation(s, precision="f64") for s in (small_slope, SMALL_SLOPE, tela.validate(small_slope))]
    for s in sims:
        s.step(20)
    assert sims[0].state() == sims[1].state() == sims[2].state()
    assert "slope" in tela.presets() and len(tela.presets()) == len(set(tela.presets()))
    assert tela.validate("slope")["collider"][0]["friction"] == 0.2


def test_solver_error_on_blow_up(small_slope):
    sim = tela.Simulation({**tela.validate(small_slope), "solver": {**tela.validate(small_slope)["solver"], "dt_s": 2e-2}}, force=True)
    with pytest.raises(tela.SolverError, match="blew up at frame"):
        sim.step(200)


def test_friction_changed_between_frames_equals_a_scene_with_it(small_slope):
    """Setting mu at frame 50 continues exactly as a run whose scene had that mu, from the same state."""
    a = tela.Simulation(small_slope, precision="f64")
    a.step(50)
    scene = tela.validate(small_slope)
    scene["collider"][0]["friction"] = 0.5
    b = tela.Simulation(scene, precision="f64")
    b.set_state(a.state())
    a.colliders[0].friction = 0.5
    assert a.colliders[0].friction == 0.5 and a.colliders[-1].name == "bump"
    a.step(50)
    b.step(50)
    assert a.state() == b.state()
    # And it slows the slide: mu = 0.5 > tan 20 deg holds the cloth, 0.2 lets it go.
    c = tela.Simulation(small_slope, precision="f64")
    c.step(100)
    assert a.positions()[:, 0].mean() < c.positions()[:, 0].mean()


def test_collider_moved_between_frames_equals_a_scene_with_it(small_slope):
    text = SMALL_SLOPE.replace("[0.1, -0.02, 0.0]", "[0.125, -0.03125, 0.0]")
    moved = text.replace("[0.125, -0.03125, 0.0]", "[0.0625, -0.03125, 0.0]")
    a = tela.Simulation(text, precision="f64")
    a.colliders[1].position = [0.0625, -0.03125, 0.0]
    assert a.colliders[1].position == [0.0625, -0.03125, 0.0]
    b = tela.Simulation(moved, precision="f64")
    a.step(60)
    b.step(60)
    # The same cloth, bit for bit (the states differ only in how the collider came to be there).
    assert a.state().digest == b.state().digest and np.array_equal(a.positions(), b.positions())
    assert a.colliders[1].position == b.colliders[1].position == [0.0625, -0.03125, 0.0]
    assert len(a.colliders) == 2 and [c.shape for c in a.colliders] == ["plane", "sphere"]
    with pytest.raises(IndexError):
        a.colliders[2]


def test_rotation_of_a_static_box_equals_a_scene_with_it():
    def scene(rot):
        return {
            "cloth": {"nx": 5, "ny": 5, "width_m": 0.4, "height_m": 0.4, "mass_kg": 0.1, "origin_m": [-0.2, 0.3, -0.2]},
            "springs": {
                "structural": {"enabled": True, "k_n_per_m": 500.0, "c_ns_per_m": 0.2},
                "shear": {"enabled": False},
            },
            "solver": {"dt_s": 1e-4, "substeps": 10},
            "collider": [{"shape": "box", "center_m": [0, 0, 0], "half_extents_m": [0.3, 0.2, 0.3], "rotation_deg": rot}],
        }

    a = tela.Simulation(scene([0.0, 0.0, 0.0]), precision="f64")
    b = tela.Simulation(scene([0.0, 0.0, 30.0]), precision="f64")
    a.colliders[0].rotation = b.colliders[0].rotation
    assert a.colliders[0].rotation == b.colliders[0].rotation
    a.step(80)
    b.step(80)
    assert a.state() == b.state()


def test_step_releases_the_gil(small_slope):
    sim = tela.Simulation(small_slope, threads=1)
    ticks = []
    worker = threading.Thread(target=sim.step, args=(400,))
    worker.start()
    while worker.is_alive():
        ticks.append(sim.frame)  # reading the frame needs the GIL and the simulation between frames
        time.sleep(0.001)
    worker.join()
    assert sim.frame == 400
    assert len(set(ticks)) > 2, "the main thread never ran while step() ran"


def test_ctrl_c_stops_between_frames(small_slope):
    sim = tela.Simulation(small_slope, threads=1)
    # Python's own Ctrl-C handler, which a process started in the background
    # by a non-interactive shell lacks (SIGINT is ignored there).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()
        with pytest.raises(KeyboardInterrupt):
            sim.step(10**7)
    finally:
        signal.signal(signal.SIGINT, previous)
    stopped = sim.frame
    assert 0 < stopped < 10**7
    # The state is a whole frame's: it goes on as a run of that many frames.
    sim.step(5)
    other = tela.Simulation(small_slope, threads=1)
    other.step(stopped + 5)
    assert sim.state() == other.state()


def test_state_bytes_are_checked(small_slope):
    data = bytearray(bytes(tela.Simulation(small_slope).state()))
    data[-20] ^= 1
    with pytest.raises(tela.SceneError, match="checksum"):
        tela.State(bytes(data))
    other = tela.Simulation("slope")
    with pytest.raises(tela.SceneError, match="points"):
        other.set_state(tela.State(bytes(tela.Simulation(small_slope).state())))
