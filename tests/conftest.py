"""Shared fixtures: the MultibodyPlant built from the committed URDF, random configurations."""

from __future__ import annotations

import os
import socket

import numpy as np
import pytest
from hypothesis import settings
from pydrake.multibody.plant import MultibodyPlant

from irb_drake.model.robot import IRB2000
from irb_drake.model.urdf import URDF_PATH, add_irb2000

# Property tests draw the same examples on every run: tests stay deterministic (with the Hypothesis
# version pinned in pyproject.toml). IRB_DRAKE_HYPOTHESIS_PROFILE=fuzz draws fresh random examples
# on each run instead, to hunt for new bugs (see docs/architecture.md, "Development").
settings.register_profile("deterministic", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("fuzz", derandomize=False, deadline=None, print_blob=True, database=None)
settings.load_profile(os.environ.get("IRB_DRAKE_HYPOTHESIS_PROFILE", "deterministic"))


@pytest.fixture(scope="session")
def plant_and_context():
    """MultibodyPlant parsed from models/irb2000.urdf (the committed file), and a context."""
    plant = MultibodyPlant(0.0)
    add_irb2000(plant, urdf=URDF_PATH.read_text())
    plant.Finalize()
    return plant, plant.CreateDefaultContext()


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def random_configurations(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` joint vectors drawn uniformly inside the joint ranges [rad]."""
    return rng.uniform(IRB2000.lower_limits, IRB2000.upper_limits, size=(n, 6))


def free_port() -> int:
    """A TCP port on the loopback address that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def assert_case_file_refused(tmp_path, capsys, text: str, message: str) -> None:
    """``irb-drake run`` of a case file holding ``text``: exit 2, one line starting ``message``, nothing written."""
    from irb_drake.cli import main

    path = tmp_path / "case.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(message), err
    assert not (tmp_path / "out").exists()
