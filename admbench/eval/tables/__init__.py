"""The paper's result tables (Tables I-V) from a results spec: reported rows from the paper next to
measured rows computed from prediction folders; rendered as Markdown, LaTeX (booktabs) and CSV.

Lower is better for every metric here; the best value of each column is bold within each group,
as in the paper. Reported numbers ship in `data/paper_reported.yaml`; what each cell measures, its unit and
decimals come from `admbench.eval.metrics`.

A measured row's `predictions:` is a prediction folder (an `admbench predict` output or any folder of
trajectory files), a prediction seed set, or a list of prediction folders; a row over several runs holds
`SeedCell`s (mean, std, n over the runs) rendered `mean ± std (n)`, and its mean decides the bold.
Every text cell is escaped for its format (Markdown, LaTeX); CSV text cells that a spreadsheet would
run as a formula (leading `=`, `+`, `-`, `@`) are prefixed with a quote, numbers stay numbers.

Modules: `layouts` (the tables and Table V's recipes), `spec` (reading a results spec), `rows` (reported,
measured and multi-run rows), `build` (a spec's tables), `cells` (best values, cell text) and one renderer each
(`markdown`, `latex`, `csv_file`), `render` (`render_tables`, the entry point of the CLI and the demo).
"""

from admbench.eval.tables.build import build_tables, row_sources
from admbench.eval.tables.csv_file import csv_text, to_csv
from admbench.eval.tables.latex import tex_escape, to_latex
from admbench.eval.tables.layouts import (
                                          ABLATION_OVERRIDES,
                                          FREE_PRESETS,
                                          LAYOUTS,
                                          TOWN_COLUMNS,
                                          Layout,
                                          carla_sequence,
                                          free_layout,
)
from admbench.eval.tables.markdown import md_escape, to_markdown
from admbench.eval.tables.render import RENDERERS, render_tables
from admbench.eval.tables.rows import (
                                          RPE_METRICS,
                                          Row,
                                          SeedCell,
                                          Table,
                                          combine_runs,
                                          measured_rows,
                                          reported_numbers,
                                          reported_rows,
                                          row_group,
)
from admbench.eval.tables.spec import CONFIG_GROUPS, SPEC_VERSION, column_sequences, load_spec, spec_layouts

__all__ = [
    "ABLATION_OVERRIDES", "CONFIG_GROUPS", "FREE_PRESETS", "LAYOUTS", "RENDERERS", "RPE_METRICS", "SPEC_VERSION",
    "TOWN_COLUMNS", "Layout", "Row", "SeedCell", "Table", "build_tables", "carla_sequence", "column_sequences",
    "combine_runs", "csv_text", "free_layout", "load_spec", "md_escape", "measured_rows", "render_tables",
    "reported_numbers", "reported_rows", "row_group", "row_sources", "spec_layouts", "tex_escape", "to_csv",
    "to_latex", "to_markdown",
]
