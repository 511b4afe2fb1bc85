"""The one YAML loader: safe types only, and a bound on what anchors and aliases may expand to.

`yaml.safe_load` builds every alias out in full, so a few hundred bytes of nested `*alias` (a
"billion laughs" file) take gigabytes; here the document's node graph is measured first and
refused when it would expand beyond ``max_values`` values.
"""

from __future__ import annotations

from typing import Any

import yaml

from admbench.errors import AdmbenchError, ConfigError

#: Values (scalars, lists, mappings) a document may expand to: far above any config or spec.
MAX_VALUES = 100_000


def yaml_problem(exc: Exception) -> str:
    """A YAML parser error on one line: the problem and where (PyYAML's own text spans several lines)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    return f"{problem} at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else problem


def _expanded_size(node: yaml.Node, memo: dict[int, int], bound: int) -> int:
    key = id(node)
    if key in memo:
        return memo[key]
    size = 1
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            size += _expanded_size(k, memo, bound) + _expanded_size(v, memo, bound)
            if size > bound:
                break
    elif isinstance(node, yaml.SequenceNode):
        for v in node.value:
            size += _expanded_size(v, memo, bound)
            if size > bound:
                break
    memo[key] = size
    return size


def load_yaml(text: str | bytes, source: str, *, error: type[AdmbenchError] = ConfigError,
              max_values: int = MAX_VALUES) -> Any:
    """Parse one YAML document from ``source`` (named in every error); None for an empty document."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise error(f"{source}: not UTF-8 text (byte {exc.start})") from None
    loader = None
    try:
        loader = yaml.SafeLoader(text)  # its reader refuses non-printable characters here already
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node, {}, max_values) > max_values:
            raise error(f"{source}: the YAML expands to more than {max_values} values through its anchors and "
                        "aliases (&name / *name); refused")
        try:
            return loader.construct_document(node)
        except (ValueError, TypeError, KeyError, IndexError, AttributeError, OverflowError) as exc:
            # PyYAML's constructors fail this way on a value its tag does not fit: an explicit one (`!!int abc`,
            # `!!timestamp x`, `!!bool maybe`) or the one a date-like plain value implies (`2001-13-45`)
            raise error(f"{source}: not valid YAML: a value does not fit its type (a tag such as !!int or "
                        f"!!timestamp, or a date): {type(exc).__name__}: {str(exc)[:120]}") from None
    except yaml.YAMLError as exc:
        raise error(f"{source}: not valid YAML: {yaml_problem(exc)}") from None
    except RecursionError:
        raise error(f"{source}: the YAML is nested too deeply to read") from None
    finally:
        if loader is not None:
            loader.dispose()
