import pytest

from dgrasp.cli.docs import BLOCKS, block_pattern
from tests.conftest import ROOT


@pytest.mark.parametrize("name", list(BLOCKS))
def test_readme_generated_blocks_are_current(name):
    readme = (ROOT / "README.md").read_text()
    block = block_pattern(name).search(readme)
    assert block, f"README.md lost its {name} markers"
    assert block.group(1) == BLOCKS[name](), "run `make docs` to regenerate the README's generated blocks"


def test_readme_names_the_two_commands():
    readme = (ROOT / "README.md").read_text()
    assert "make reproduce" in readme and "make test" in readme
