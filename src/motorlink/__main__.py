"""``python -m motorlink ARGS``: the ``motorlink`` command (:func:`motorlink.cli.main`)."""
from __future__ import annotations

import sys

from .cli import main

sys.exit(main())
