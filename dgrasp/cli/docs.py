"""The README's generated blocks (between `<!-- NAME:start -->` and `<!-- NAME:end -->`): `python -m dgrasp.cli.docs`
rewrites them from the code, and a test keeps them current."""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path

from dgrasp.failures import markdown_list
from dgrasp.spec import reference_markdown

BLOCKS: dict[str, Callable[[], str]] = {"spec-reference": reference_markdown, "failure-reasons": markdown_list}


def block_pattern(name: str) -> re.Pattern:
    return re.compile(rf"<!-- {name}:start -->\n(.*?)<!-- {name}:end -->", re.S)


def updated(text: str) -> str:
    """`text` with every generated block rewritten."""
    for name, make in BLOCKS.items():
        body = make()
        text = block_pattern(name).sub(lambda _m, n=name, b=body: f"<!-- {n}:start -->\n{b}<!-- {n}:end -->", text)
    return text


def main(path: str = "README.md") -> int:
    p = Path(path)
    p.write_text(updated(p.read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
