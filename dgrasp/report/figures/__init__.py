"""The figures, one function per figure: DataFrames in, a matplotlib Figure out (nothing saved here).

`paper` draws the paper's Fig. 4–7; `studies` draws dgrasp's own (success against speed, prediction error,
failure reasons, a trial from above, compute cost). `dgrasp.report.plots` plans and saves them.
"""
