"""Simulation.record: the files pass the exporters' own checks
(crates/tela-export/tests/tools, run on the CLI's files in
crates/tela-cli/tests/export.rs), against OBJs that `tela run` wrote for the
same frames."""

import subprocess
import sys

import pytest

import tela
from conftest import ROOT, tela_run

TOOLS = ROOT / "crates" / "tela-export" / "tests" / "tools"
SCENE = ROOT / "crates" / "tela-export" / "tests" / "every-shape.toml"


def check(*cmd):
    done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    assert done.returncode == 0, f"{cmd} failed:\n{done.stdout}{done.stderr}"


@pytest.fixture(scope="module")
def cli_objs(tela_bin, tmp_path_factory):
    """OBJs of frames 0, 10, ..., 40 from the CLI: the record must hold the same cloth."""
    d = tmp_path_factory.mktemp("cli")
    tela_run(tela_bin, SCENE, d / "out", "--frames", 40, "--export-obj", d / "obj", "--every", 10)
    return d / "obj"


@pytest.mark.parametrize("name,checker", [("run.usda", "check_usd.py"), ("run.glb", "check_glb.py")])
def test_record_passes_the_exporters_checks(tmp_path, cli_objs, name, checker):
    sim = tela.Simulation(SCENE)
    summary = sim.record(tmp_path / name, 40, 10)
    assert sim.frame == 40
    assert (summary["frames"], summary["first_frame"], summary["last_frame"]) == (5, 0, 40)
    assert summary["bytes"] == (tmp_path / name).stat().st_size > 0
    check(sys.executable, TOOLS / checker, tmp_path / name, cli_objs, 10, 40)
    if name.endswith(".glb"):
        check("node", TOOLS / "validate-gltf.mjs", tmp_path / name)


def test_record_refuses_bad_arguments(tmp_path):
    sim = tela.Simulation(SCENE)
    with pytest.raises(tela.SceneError, match="usda"):
        sim.record(tmp_path / "run.fbx", 2)
    with pytest.raises(tela.SceneError, match="every"):
        sim.record(tmp_path / "run.usda", 2, 0)
    assert sim.frame == 0
