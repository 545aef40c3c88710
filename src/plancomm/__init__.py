"""plancomm: a reproduction book for "Communicating Plans, Not Percepts" (Hill, Koh and
Jishnuanandh, NeurIPS 2025 workshops).

The package holds everything the book's chapters reuse: the grid world (:mod:`plancomm.env`),
the budgets (:mod:`plancomm.budgets`), rollouts and scripted reference policies, plots and the
command line (``python -m plancomm``).
"""

__version__ = "0.1.0"
