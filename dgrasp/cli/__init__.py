"""The command line (`dgrasp ...`): Typer commands in `app`, their bodies in `commands`, `validate`'s text in
`describe`, the documents' generated blocks in `docs`. A thin layer: every command calls functions that return data.

May import: any package.
"""
