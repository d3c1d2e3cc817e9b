"""The documents' generated blocks (between `<!-- NAME:start -->` and `<!-- NAME:end -->`): `python -m
dgrasp.cli.docs` (`make docs`) rewrites them from the code, and a test keeps them current."""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path

from dgrasp.failures import markdown_list
from dgrasp.spec import reference_markdown

BLOCKS: dict[str, dict[str, Callable[[], str]]] = {  # file (from the repository root) → block name → its text
    "README.md": {"failure-reasons": markdown_list},
    "docs/spec.md": {"spec-reference": reference_markdown},
}


def block_pattern(name: str) -> re.Pattern:
    return re.compile(rf"<!-- {name}:start -->\n(.*?)<!-- {name}:end -->", re.S)


def updated(text: str, blocks: dict[str, Callable[[], str]]) -> str:
    """`text` with each of `blocks` rewritten."""
    for name, make in blocks.items():
        body = make()
        text = block_pattern(name).sub(lambda _m, n=name, b=body: f"<!-- {n}:start -->\n{b}<!-- {n}:end -->", text)
    return text


def main(root: str = ".") -> int:
    for name, blocks in BLOCKS.items():
        path = Path(root) / name
        path.write_text(updated(path.read_text(), blocks))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
