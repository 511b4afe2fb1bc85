"""The command line parses options and prints; what to do is decided in the stages (docs/evaluation.md: the
CLI is a thin layer), and the demo is a list of short steps.

A command's typer signature (its options) is parsing, however long; what is measured is a function's body, from
its first statement after the docstring to its end. The longest bodies in admbench/cli/ were 27-33 lines
when this test was written (train, predict, `experiment routing`, `preprocess carla-loc`), eval's 20.
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import admbench.cli
import admbench.demo as demo

CLI = Path(admbench.cli.__file__).parent

#: The most lines a function body in admbench/cli/ may have (with margin over the longest, 33).
MAX_CLI_BODY = 40

#: The most lines a demo step (and `run_demo` itself) may have, `def` line and docstring included.
MAX_STEP_LINES = 25


def _functions(tree: ast.AST):
    return [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def _body_lines(fn: ast.FunctionDef) -> int:
    body = fn.body
    if len(body) > 1 and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        body = body[1:]
    return fn.end_lineno - body[0].lineno + 1


def test_every_cli_function_is_short():
    long = []
    for path in sorted(CLI.glob("*.py")):
        for fn in _functions(ast.parse(path.read_text(), str(path))):
            if _body_lines(fn) > MAX_CLI_BODY:
                long.append(f"{path.name}:{fn.lineno} {fn.name}: {_body_lines(fn)} lines")
    assert not long, f"longer than {MAX_CLI_BODY} lines (move the decisions into the stage):\n" + "\n".join(long)


def test_the_checker_counts_nested_functions_and_skips_docstrings():
    tree = ast.parse("def outer():\n    '''doc\n    more'''\n    def inner():\n        a = 1\n        return a\n"
                     "    return inner\n")
    lengths = {fn.name: _body_lines(fn) for fn in _functions(tree)}
    assert lengths == {"outer": 4, "inner": 2}


def test_eval_command_leaves_the_decisions_to_the_eval_stage():
    """Which runs and sequences, the ground truth and its checks, what is scored: `admbench.eval.scoring`."""
    tree = ast.parse((CLI / "eval.py").read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert "admbench.eval.scoring" in imported
    assert not imported & {"admbench.predict.folder", "admbench.eval.frame_times", "admbench.eval.run_names"}
    assert not names & {"evaluate", "load_ground_truth", "load_predictions", "with_times"}


def test_run_demo_is_a_list_of_short_steps():
    names = [name for name, _ in demo.STEPS]
    assert names == ["synth_carla", "synth_kitti", "preprocess", "pretrain", "finetune", "predict", "routing",
                     "baselines", "tables", "summary"]   # the keys of summary.json's timings (`<name>_s`)
    long = {}
    for name, step in [*demo.STEPS, ("run_demo", demo.run_demo)]:
        lines = len(inspect.getsource(step).rstrip().splitlines())
        if lines > MAX_STEP_LINES:
            long[name] = lines
    assert not long, f"steps longer than {MAX_STEP_LINES} lines: {long}"
    assert "STEPS" in inspect.getsource(demo.run_demo)
