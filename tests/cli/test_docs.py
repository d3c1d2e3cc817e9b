"""The documents for users: the generated blocks are current, and README.md stays a short guide."""

import re

import pytest

from dgrasp.cli.docs import BLOCKS, block_pattern
from tests.conftest import ROOT

README = ROOT / "README.md"


@pytest.mark.parametrize(("file", "name"), [(f, n) for f, blocks in BLOCKS.items() for n in blocks])
def test_generated_blocks_are_current(file, name):
    text = (ROOT / file).read_text()
    block = block_pattern(name).search(text)
    assert block, f"{file} lost its {name} markers"
    assert block.group(1) == BLOCKS[file][name](), "run `make docs` to regenerate the generated blocks"


def test_the_readme_is_a_short_guide_without_commit_hashes():
    text = README.read_text()
    assert len(text.splitlines()) <= 300
    assert not re.search(r"\b[0-9a-f]{7,40}\b", text), re.search(r"\b[0-9a-f]{7,40}\b", text)
    assert "make reproduce" in text and "make test" in text


def test_every_document_the_readme_links_exists():
    for link in re.findall(r"\]\(([^)#]+)\)", README.read_text()):
        if not link.startswith("http"):
            assert (ROOT / link).exists(), link


def test_the_readmes_spec_in_brief_is_a_valid_spec(tmp_path):
    from dgrasp.spec import load_spec

    block = re.search(r"```yaml\n(.*?)```", README.read_text(), re.S).group(1)
    (tmp_path / "brief.yaml").write_text(block)
    spec = load_spec(tmp_path / "brief.yaml")
    assert (spec.path.type, spec.robot, spec.controller.type) == ("linear", "panda", "intercept")
