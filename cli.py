"""Root shim for `python cli.py ...` in a checkout; the installed command is `dgrasp` (dgrasp.cli.app:app)."""

from dgrasp.cli.app import app

if __name__ == "__main__":
    app(prog_name="dgrasp")
