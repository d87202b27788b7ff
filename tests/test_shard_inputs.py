"""A shard reads its config and script again in its own process and checks them against the
sha256s the run started with: a config or script edited during a run is refused, never
rendered into the same folder as frames of another scene (issue 27: no test noticed when the
check was removed)."""

from __future__ import annotations

import pickle
import shutil

import pytest
from conftest import ROOT
from output_cases import invoke

from dodgeshade.errors import UserError
from dodgeshade.runs.spec import RenderSpec


@pytest.fixture
def files(tmp_path):
    config = tmp_path / "scene.toml"
    shutil.copy(ROOT / "configs" / "tiny.toml", config)
    script = tmp_path / "take.inputs"
    assert invoke("simulate", config, "--ticks", "30", "--record", script).code == 0
    return config, script


def _in_a_worker(spec: RenderSpec) -> RenderSpec:
    return pickle.loads(pickle.dumps(spec))  # what a worker process gets: the fields, nothing loaded


def test_a_worker_reads_the_same_config_and_script(files):
    config, script = files
    worker = _in_a_worker(RenderSpec.load(str(config), str(script)))
    assert worker.scene.sha256 == RenderSpec.load(str(config), str(script)).scene.sha256
    assert worker.script is not None


def test_a_config_edited_during_the_run_is_refused_in_the_worker(files):
    config, script = files
    worker = _in_a_worker(RenderSpec.load(str(config), str(script)))
    config.write_text(config.read_text().replace("seed = 3", "seed = 4"))
    with pytest.raises(UserError, match="changed since the run started"):
        worker.scene  # noqa: B018


def test_a_script_edited_during_the_run_is_refused_in_the_worker(files):
    config, script = files
    worker = _in_a_worker(RenderSpec.load(str(config), str(script)))
    script.write_bytes(script.read_bytes() + b"\n")
    with pytest.raises(UserError, match="changed since the run started"):
        worker.script  # noqa: B018
