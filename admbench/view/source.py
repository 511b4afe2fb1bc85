"""What a path given to `admbench view` is: a store, a prediction folder, or a run folder (and what it brings).

A prediction folder brings its predicted trajectories and router weights, and names the store it was
predicted from; a run brings its newest prediction folder (`admbench.view.run_view`). Anything else is one
line naming the path and what is accepted.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from admbench.ownership import output_kind
from admbench.view.sdk import ViewerError

ACCEPTED = "a store (admbench preprocess), a prediction folder (admbench predict) or a run folder (admbench train)"


@dataclass
class ViewSource:
    """The store (if any) and the prediction folder (if any) a recording is made from."""

    kind: str                     #: store, predictions or run
    store: Path | None
    predictions: Path | None


def classify(path: Path, store: Path | None = None) -> ViewSource:
    """Resolve ``path`` (and an explicit ``store``, which wins over the one a prediction names)."""
    from admbench.predict import folder as pf
    from admbench.view.run_view import latest_predictions

    path = Path(path)
    if not path.exists():
        raise ViewerError(f"{path}: no such file or folder; give {ACCEPTED}")
    if path.name == pf.TRAJECTORIES and output_kind(path.parent) == pf.KIND:
        path = path.parent
    kind = output_kind(path)
    if kind == "store":
        return ViewSource("store", store or path, None)
    if kind == pf.KIND:
        return ViewSource("predictions", store, path)
    if kind == "run":
        found = latest_predictions(path)
        if found is None and store is None:
            raise ViewerError(f"{path}: no prediction folder made from this run was found beside it (admbench "
                              f"predict {path} STORE OUT writes one); give that folder, or --store STORE to see "
                              "the data alone")
        return ViewSource("run", store, found)
    if kind in (pf.SET_KIND, "seed-set"):
        raise ViewerError(f"{path}: is a seed set; view one of its seeds, e.g. {path / 'seed-0'}")
    raise ViewerError(f"{path}: not {ACCEPTED}" + (f" (it is an admbench {kind} folder)" if kind else ""))
