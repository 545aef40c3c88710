"""Where the book's committed results live, found from the package rather than the working
directory (nbmake runs every notebook in its own folder)."""

from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = "PLANCOMM_DATA"


def repo_root() -> Path:
    """The checkout that holds ``src/plancomm`` (the package is installed editable)."""
    return Path(__file__).resolve().parents[2]


def data_dir() -> Path:
    """The ``data/`` folder: ``PLANCOMM_DATA`` if set, else the checkout's ``data/``."""
    override = os.environ.get(ENV_VAR)
    path = Path(override) if override else repo_root() / "data"
    if not path.is_dir():
        raise ValueError(
            f"data directory {str(path)!r} does not exist: install the package editable from "
            f"its checkout (pip install -e .) or set {ENV_VAR} to the folder that holds the "
            "book's results"
        )
    return path
