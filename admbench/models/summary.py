"""Trainable-parameter counts per module, to check the paper's ~34 M and to see where they go."""

from __future__ import annotations

from collections import OrderedDict

from torch import nn


def parameter_table(model: nn.Module, depth: int = 2) -> list[tuple[str, int]]:
    """[(module path truncated to `depth` components, trainable parameters)], in definition order,
    with a final ('total', n) row."""
    rows: OrderedDict[str, int] = OrderedDict()
    for name, p in model.named_parameters():
        if p.requires_grad:
            parts = name.split(".")
            key = ".".join(parts[: min(depth, len(parts) - 1)]) or name
            rows[key] = rows.get(key, 0) + p.numel()
    table = list(rows.items())
    table.append(("total", sum(n for _, n in table)))
    return table


def format_parameter_table(table: list[tuple[str, int]]) -> str:
    """A plain-text table: module, parameters, share of total."""
    total = table[-1][1] or 1
    width = max(len(k) for k, _ in table)
    lines = [f"{'module':<{width}}  {'params':>12}  {'share':>6}"]
    lines += [f"{k:<{width}}  {n:>12,}  {100 * n / total:>5.1f}%" for k, n in table]
    return "\n".join(lines)
