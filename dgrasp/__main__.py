from dgrasp.cli.app import app

app(prog_name="dgrasp")
