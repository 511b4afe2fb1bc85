"""`admbench benchmark robustness`: every method under every sensor degradation, on the same frames, in one table.

In the manner of Robo3D: each condition (`admbench.degrade.conditions`) at three severities is applied per
frame with its own seed, so every method sees identical degraded data; each method (`methods`) is run per cell
(method × condition × severity × training seed), each cell is scored by the project's evaluation and written as
one file (`cells`), and the cells are summarised (`summary`: resilience, mRR, corruption error, mCE) and rendered
(`render`: Markdown, LaTeX, CSV, JSON, a heatmap). See docs/benchmark.md.
"""
