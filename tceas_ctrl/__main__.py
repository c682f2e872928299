"""``python -m tceas_ctrl``: the same as the ``tceas-ctrl`` command."""

import sys

from .cli import main

sys.exit(main())
