"""What becomes of run folders: figures (`figures/`, `plots`), results/README.md (`readme`, `markdown`) and
comparisons (`compare`), from the folders' CSVs, spec.yaml and run.json alone (`catalog/` reads them).

May import: spec, and dgrasp's shared modules; never the simulator, a trial or a run.
"""
