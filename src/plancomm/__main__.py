"""``python -m plancomm``."""

import sys

from .cli import main

sys.exit(main())
