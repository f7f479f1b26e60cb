"""Shared fixtures of the Python tests.

`scripts/test` sets NAODRL_BIN (the naodrl binary), NAODRL_FMU_DIR (where `naodrl pack` put
DrlController.fmu and NaoPlant.fmu) and NAODRL_SCRATCH (a directory for outputs). Without
NAODRL_FMU_DIR the FMUs are packed once per session into a temporary directory with NAODRL_BIN
(default: target/release/naodrl).
"""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def naodrl_bin():
    """Path of the naodrl binary."""
    path = Path(os.environ.get("NAODRL_BIN", ROOT / "target" / "release" / "naodrl"))
    if not path.is_file():
        pytest.skip(f"{path} is not built (cargo build --release --workspace)")
    return path


@pytest.fixture(scope="session")
def fmu_dir(naodrl_bin, tmp_path_factory):
    """The directory holding DrlController.fmu and NaoPlant.fmu."""
    if "NAODRL_FMU_DIR" in os.environ:
        return Path(os.environ["NAODRL_FMU_DIR"])
    out = tmp_path_factory.mktemp("fmus")
    subprocess.run([str(naodrl_bin), "pack", "--out", str(out)], check=True)
    return out


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir):
    """Path of DrlController.fmu."""
    return str(fmu_dir / "DrlController.fmu")


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir):
    """Path of NaoPlant.fmu."""
    return str(fmu_dir / "NaoPlant.fmu")


@pytest.fixture
def scratch(tmp_path, request):
    """A fresh directory for a test's files: under NAODRL_SCRATCH when set, else tmp_path."""
    base = os.environ.get("NAODRL_SCRATCH")
    if not base:
        return tmp_path
    path = Path(base) / "pytest" / request.node.name
    path.mkdir(parents=True, exist_ok=True)
    return path
