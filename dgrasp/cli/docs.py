"""The documents' generated blocks (between `<!-- NAME:start -->` and `<!-- NAME:end -->`): `python -m
dgrasp.cli.docs` (`make docs`) rewrites them from the code, and a test keeps them current."""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path

from dgrasp.failures import markdown_list
from dgrasp.spec import reference_markdown


def wall_clock_text() -> str:
    """The wall-clock columns of each run-folder file (dgrasp.runs.tables.wall_clock_columns), one line."""
    from dgrasp.runs.tables import wall_clock_columns

    parts = [f"`{name}`: " + ", ".join(f"`{c}`" for c in cols) for name, cols in wall_clock_columns().items()]
    return "; ".join(parts) + ".\n"


BLOCKS: dict[str, dict[str, Callable[[], str]]] = {  # file (from the repository root) → block name → its text
    "README.md": {"failure-reasons": markdown_list, "wall-clock-columns": wall_clock_text},
    "docs/spec.md": {"spec-reference": reference_markdown},
    "docs/cli.md": {"wall-clock-columns": wall_clock_text},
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
