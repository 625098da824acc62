"""``python -m stewart_sim``: the stewart-sim command (app.cli)."""

import sys

from .app.cli import main

sys.exit(main())
