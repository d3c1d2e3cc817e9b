"""Root shim for `python cli.py ...` in a checkout; the installed command is `dgrasp` (dgrasp.cli.app:main)."""

from dgrasp.cli.app import main

if __name__ == "__main__":
    main()
