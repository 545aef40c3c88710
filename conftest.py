"""Test-session settings shared by the unit tests and the notebooks that nbmake executes."""

import os

# The notebooks run at the smoke budget under pytest: nbmake starts each kernel with this
# process's environment, so every chapter reads PLANCOMM_BUDGET=smoke.
os.environ["PLANCOMM_BUDGET"] = "smoke"
# One torch thread per process: faster and steadier than two for the small batches here.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_collection_modifyitems(config, items):
    """Every notebook (an nbmake item) is slow: ``pytest -m "not slow"`` is the daily suite."""
    import pytest

    for item in items:
        if str(item.fspath).endswith(".ipynb"):
            item.add_marker(pytest.mark.slow)
