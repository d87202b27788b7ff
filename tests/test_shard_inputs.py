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


def test_a_worker_gets_the_fields_only_and_reads_them_when_asked(files):
    config, script = files
    spec = RenderSpec.load(str(config), str(script))
    assert "scene" in spec.__dict__ and "script" in spec.__dict__  # loaded here
    worker = _in_a_worker(spec)
    assert "scene" not in worker.__dict__ and "script" not in worker.__dict__ and worker == spec
    assert worker.script.events == spec.script.events
    spec.resources  # noqa: B018  (loaded once, kept by `but`)
    changed = spec.but(frames="0:2")
    assert changed.frames != spec.frames
    for loaded in ("scene", "script", "resources"):
        assert changed.__dict__[loaded] is spec.__dict__[loaded], loaded


def test_a_worker_given_the_bytes_needs_neither_file(files):
    config, script = files
    spec = RenderSpec.load(str(config), str(script)).with_bytes()
    assert spec.config.data == config.read_bytes() and spec.inputs.data == script.read_bytes()
    worker = _in_a_worker(spec)
    config.unlink()
    script.unlink()
    assert worker.scene.sha256 == spec.config.sha256
    assert worker.script.events == spec.script.events


def test_bytes_that_are_not_the_runs_are_refused(files):
    import dataclasses

    config, script = files
    spec = RenderSpec.load(str(config), str(script)).with_bytes()
    edited = dataclasses.replace(spec.config, data=spec.config.data.replace(b"seed = 3", b"seed = 4"))
    with pytest.raises(UserError, match="changed since the run started") as refused:
        _in_a_worker(spec.but(config=edited)).scene  # noqa: B018
    assert f"the run's {spec.config.sha256})" in str(refused.value)
    torn = dataclasses.replace(spec.inputs, data=spec.inputs.data[:-1])
    with pytest.raises(UserError, match="a shard must replay the same inputs"):
        _in_a_worker(spec.but(inputs=torn)).script  # noqa: B018


def test_the_autopilot_has_no_script_to_check(files):
    config, _ = files
    worker = _in_a_worker(RenderSpec.load(str(config)).with_bytes())
    assert worker.inputs is None and worker.script is None and worker.config.data == config.read_bytes()
