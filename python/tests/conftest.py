import os
import shutil
import subprocess

import pytest

SOURCE = os.environ.get("STOCKLINE_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
BINARY = os.environ.get("STOCKLINE_BINARY", os.path.join(SOURCE, "build", "release", "stockline"))


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE


@pytest.fixture(scope="session")
def dem_result(tmp_path_factory):
    """A tiny DEM charging result (2 circles, periodic 10 deg sector), made once by the CLI."""
    d = tmp_path_factory.mktemp("dem")
    out = d / "tiny.h5"
    subprocess.run([BINARY, "simulate", os.path.join(SOURCE, "tests/dem_scenes/data/tiny-charging.toml"),
                    "--set", "furnace.side=\"periodic\"", "--threads", "1", "-q", "--out", str(out)], check=True)
    return out


@pytest.fixture(scope="session")
def golden_dem(source_dir):
    """The stored golden charging result (tests/golden/data), for tests that need no fresh DEM run."""
    return os.path.join(source_dir, "tests/golden/data/charging-periodic.h5")
