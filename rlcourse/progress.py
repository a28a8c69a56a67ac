"""The progress bar of training: a widget in JupyterLab, a text bar in a terminal.

``tqdm.auto`` picks the widget (``tqdm.notebook``, needs ipywidgets) inside a Jupyter kernel
and the text bar elsewhere. The widget is displayed once, where the cell's output starts,
and then updated in place, so it stays in one place above the live plot.
"""

from __future__ import annotations

from typing import Any

from tqdm.auto import tqdm

__all__ = ["progress_bar"]


def progress_bar(
    total: int, *, enabled: bool = True, desc: str = "training", unit: str = "ep"
) -> Any:
    """A bar over ``total`` episodes, or other ``unit``s (``enabled=False``: a silent one with
    the same methods)."""
    return tqdm(total=total, disable=not enabled, desc=desc, unit=unit, dynamic_ncols=True)
