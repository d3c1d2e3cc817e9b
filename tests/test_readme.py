import re

from dgrasp.spec import reference_markdown
from tests.conftest import ROOT


def test_readme_spec_reference_is_current():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- spec-reference:start -->\n(.*)<!-- spec-reference:end -->", readme, re.S)
    assert block, "README.md lost its spec-reference markers"
    assert block.group(1) == reference_markdown(), "run `make docs` to regenerate the README's spec reference"


def test_readme_names_the_two_commands():
    readme = (ROOT / "README.md").read_text()
    assert "make reproduce" in readme and "make test" in readme
