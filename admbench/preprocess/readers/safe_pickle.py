"""Unpickling with an allow-list, because a pickle can execute arbitrary code when loaded.

Raw CARLA-Loc ships its data as Python pickles. `pickle.load` would import and call whatever the
file names (``os.system`` included), so every global a pickle refers to is checked against a short
allow-list: numpy arrays, dtypes and scalars, plain containers and numbers. Anything else is
refused with an `InputError` naming the class and the file, before it is imported.
"""

from __future__ import annotations

import io
import pickle
from pathlib import Path
from typing import Any

from admbench.errors import InputError

#: (module, name) pairs a pickle may refer to. Both numpy 1 (`numpy.core`) and numpy 2
#: (`numpy._core`) spellings, since the raw files may come from either, and the Python 2
#: `__builtin__` spelling that protocol-2 pickles use.
ALLOWED_GLOBALS: frozenset[tuple[str, str]] = frozenset(
    [(mod, "_reconstruct") for mod in ("numpy.core.multiarray", "numpy._core.multiarray")]
    + [(mod, "scalar") for mod in ("numpy.core.multiarray", "numpy._core.multiarray")]
    + [(mod, "_frombuffer") for mod in ("numpy.core.numeric", "numpy._core.numeric")]
    + [("numpy", "ndarray"), ("numpy", "dtype")]
    + [(mod, n) for mod in ("builtins", "__builtin__")
       for n in ("set", "frozenset", "list", "dict", "tuple", "int", "float", "complex", "bool", "str", "bytes",
                 "bytearray")]
    + [("collections", "OrderedDict"), ("_codecs", "encode")]
)


class _AllowListUnpickler(pickle.Unpickler):
    def __init__(self, file: io.BufferedIOBase, source: str | Path | None):
        super().__init__(file)
        self._source = source

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) not in ALLOWED_GLOBALS:
            raise InputError(
                f"refusing to unpickle {module}.{name}: only numpy arrays, dtypes and plain "
                "containers/numbers are allowed (a pickle can run code when loaded)",
                path=self._source,
            )
        return super().find_class(module, name)


def safe_loads(data: bytes, source: str | Path | None = None) -> Any:
    """Unpickle ``data`` with the allow-list; ``source`` names the file in error messages."""
    try:
        return _AllowListUnpickler(io.BytesIO(data), source).load()
    except InputError:
        raise
    except Exception as exc:  # truncated or corrupt pickles raise a zoo of types
        raise InputError(f"not a readable pickle ({type(exc).__name__}: {exc})", path=source) from None


def safe_load(path: str | Path) -> Any:
    """Read and unpickle the file at ``path`` with the allow-list."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", path=path) from None
    return safe_loads(data, source=path)
