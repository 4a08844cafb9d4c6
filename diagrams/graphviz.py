"""Writing a Diagram's Graphviz picture: the `.dot` text always, an `.svg` where `dot` is on PATH."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from pydrake.systems.framework import Diagram


def write_graphviz(diagram: Diagram, path: str | Path, *, max_depth: int = 1) -> list[Path]:
    """Writes `path` (a .dot file) and, when Graphviz is installed, the .svg beside it.

    Returns the files written.
    """
    path = Path(path)
    if path.suffix != ".dot":
        path = path.with_suffix(".dot")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(diagram.GetGraphvizString(max_depth=max_depth))
    written = [path]
    dot = shutil.which("dot")
    if dot is not None:
        svg = path.with_suffix(".svg")
        subprocess.run([dot, "-Tsvg", str(path), "-o", str(svg)], check=True,
                       capture_output=True, timeout=60)
        written.append(svg)
    return written
