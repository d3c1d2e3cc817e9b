"""Root shim for `python cli.py ...` in a checkout; the installed command is `dgrasp` (dgrasp.cli:app)."""

from dgrasp.cli import app

if __name__ == "__main__":
    app(prog_name="dgrasp")
