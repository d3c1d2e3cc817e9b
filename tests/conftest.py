from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "experiments"


@pytest.fixture
def write_spec(tmp_path):
    """Write YAML text to a spec file in tmp_path and return its path."""

    def write(text: str, name: str = "spec.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


TABLES = ROOT / "tests" / "fixtures" / "tables"  # t_pose tables the tests' settings use, built by the sweep


@pytest.fixture(autouse=True, scope="session")
def _isolated_cache(tmp_path_factory):
    """Auto-built t_pose tables go to a per-session folder, not the user's cache. It starts with the committed
    tables of the tests' settings (`python -m tests.fixture_runs --tables` rebuilds them): a sweep costs a minute
    a setting, and test_fixture_runs.py checks that the sweep still measures what it did."""
    import os
    import shutil

    old = os.environ.get("DGRASP_CACHE")
    cache = tmp_path_factory.mktemp("dgrasp-cache")
    if TABLES.is_dir():
        shutil.copytree(TABLES, cache / "tpose")
    os.environ["DGRASP_CACHE"] = str(cache)
    yield
    if old is None:
        os.environ.pop("DGRASP_CACHE", None)
    else:
        os.environ["DGRASP_CACHE"] = old


def _pybullet_blocked() -> bool:
    """Whether this run blocks pybullet (tests/no_pybullet/sitecustomize.py on PYTHONPATH: `make test-fast`)."""
    import sys

    return any(type(finder).__name__ == "NoPyBullet" for finder in sys.meta_path)


def pytest_ignore_collect(collection_path, config):
    """With pybullet blocked, a test module that is all simulation (`pytestmark = pytest.mark.sim`) is not even
    imported: its imports need the simulator. Any other module must import and run without it."""
    if collection_path.suffix == ".py" and collection_path.name.startswith("test_") and _pybullet_blocked():
        return "pytestmark = pytest.mark.sim" in collection_path.read_text()
    return None
