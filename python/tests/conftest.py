"""Shared fixtures: a small simulated data set, a model trained on it, and the skillseg binary
to compare against."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

import skillseg

REPOSITORY = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def data_dir(tmp_path_factory):
    """Two simulated teachers' stamping and assembly demonstrations on the bench setup."""
    directory = tmp_path_factory.mktemp("data")
    skillseg.simulate(
        directory, users=2, kinds=["stamping", "assembly"], families=["bench"], seed=7
    )
    return directory


@pytest.fixture(scope="session")
def model(data_dir):
    """A model trained on user 1 of the data set."""
    return skillseg.train(data_dir, users=[1])


@pytest.fixture(scope="session")
def model_path(model, tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "model.json"
    model.save(path)
    return path


@pytest.fixture(scope="session")
def held_out(data_dir):
    """A demonstration of user 2, whom the model never saw."""
    manifest = (data_dir / "manifest.json").read_text()
    files = sorted(data_dir.glob("user2-*.csv"))
    assert files, manifest
    return files[0]


@pytest.fixture(scope="session")
def cli():
    """The `skillseg` binary: $SKILLSEG_BIN, else the workspace's debug or release build,
    else one on PATH. In CI (CI=true) its absence fails the tests that need it."""
    candidates = [
        os.environ.get("SKILLSEG_BIN"),
        REPOSITORY / "target" / "debug" / "skillseg",
        REPOSITORY / "target" / "release" / "skillseg",
        shutil.which("skillseg"),
    ]
    for candidate in candidates:
        if candidate and Path(candidate).is_file():
            binary = str(candidate)

            def run(*args, check=True):
                result = subprocess.run(
                    [binary, *map(str, args)], capture_output=True, text=True
                )
                if check:
                    assert result.returncode == 0, result.stderr
                return result

            return run
    if os.environ.get("CI") == "true":
        pytest.fail("no skillseg binary (build it with `cargo build -p skillseg`)")
    pytest.skip("no skillseg binary: build it with `cargo build -p skillseg` or set SKILLSEG_BIN")
