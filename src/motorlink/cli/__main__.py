"""``python -m motorlink.cli ARGS``: the ``motorlink`` command."""
from __future__ import annotations

import sys

from .entry import main

sys.exit(main())
