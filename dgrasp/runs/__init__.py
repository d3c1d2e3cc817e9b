"""Batches of trials into run folders: `batch` (the grid of settings × trials), `preflight` (every check that
writes nothing), `folders` (a run folder's files), `journal` (trials.jsonl, resumable), `lock` (one run per folder),
`tables` (trials.csv and summary.csv) and `measurements` (sweeps and traces as folders).

May import: trial, controllers, tpose, sim, predict, planning, motion, spec, and dgrasp's shared modules.
"""
