from dgrasp.cli import app

app(prog_name="dgrasp")
