"""`make reproduce`: regenerate results/ from experiments/ with the engines that exist."""

from __future__ import annotations

import argparse
import importlib
import sys

STEPS = [
    ("t_pose sweep", "sweep"),
    ("evaluations", "evaluate"),
    ("figures", "plots"),
]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dgrasp.reproduce", description=__doc__)
    parser.add_argument("--workers", type=int, default=None)
    parser.parse_args(argv)
    missing = []
    for label, module in STEPS:
        try:
            importlib.import_module(f"dgrasp.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"dgrasp.{module}":
                raise
            missing.append(f"{label} (dgrasp/{module}.py)")
    if missing:
        print("reproduce: not built yet: " + "; ".join(missing), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
