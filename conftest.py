"""Test-session settings shared by the unit tests and the notebooks that nbmake executes."""

import os

# The notebooks run at the smoke budget under pytest: nbmake starts each kernel with this
# process's environment, so every chapter reads PLANCOMM_BUDGET=smoke.
os.environ["PLANCOMM_BUDGET"] = "smoke"
# One torch thread per process: faster and steadier than two for the small batches here.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
