"""The command blocks the docs promise to run on the demo's outputs do run, as written.

A block fenced as ```` ```bash demo ```` in README.md or docs/*.md is run line by line (comments stripped)
in a folder where ``demo-out`` holds the demo's outputs (linked entry by entry, so what the commands write
lands beside them and the demo folder is left as it was), with this checkout's ``admbench`` (and evo's tools) first
on PATH."""

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from tests.test_demo import demo  # noqa: F401  (the module's demo fixture: run once, or reused)

REPO = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```bash demo\n(.*?)^```", re.S | re.M)
pytestmark = pytest.mark.xdist_group("demo")


def demo_blocks() -> list[tuple[str, list[str]]]:
    """(file, commands) of every ``bash demo`` block."""
    found = []
    for path in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        for body in FENCE.findall(path.read_text()):
            lines = [line.split("  #")[0].strip() for line in body.splitlines()]
            found.append((path.name, [line for line in lines if line and not line.startswith("#")]))
    return found


def test_the_readme_has_a_block_of_commands_on_the_demo_outputs():
    blocks = dict(demo_blocks())
    assert len(blocks.get("README.md", [])) >= 5
    assert all(cmd.startswith(("admbench ", "evo_")) for cmds in blocks.values() for cmd in cmds)
    assert "baseline_and_bags.md" in blocks


@pytest.mark.slow
def test_demo_blocks_run_as_written(demo, tmp_path):   # noqa: F811
    out, _ = demo
    work = tmp_path / "work"
    (work / "demo-out").mkdir(parents=True)
    for entry in out.iterdir():
        (work / "demo-out" / entry.name).symlink_to(entry.resolve())
    env = {**os.environ, "MPLBACKEND": "Agg",
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    for name, commands in demo_blocks():
        for cmd in commands:
            proc = subprocess.run(shlex.split(cmd), cwd=work, env=env, capture_output=True, text=True, timeout=600)
            assert proc.returncode == 0, f"{name}: `{cmd}` exited {proc.returncode}:\n{proc.stderr[-2000:]}"
