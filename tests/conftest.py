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


@pytest.fixture(autouse=True, scope="session")
def _isolated_cache(tmp_path_factory):
    """Auto-built t_pose tables go to a per-session folder, not the user's cache."""
    import os

    old = os.environ.get("DGRASP_CACHE")
    os.environ["DGRASP_CACHE"] = str(tmp_path_factory.mktemp("dgrasp-cache"))
    yield
    if old is None:
        os.environ.pop("DGRASP_CACHE", None)
    else:
        os.environ["DGRASP_CACHE"] = old
