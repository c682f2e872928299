"""``python -m tceas_ctrl``: the same as the ``tceas-ctrl`` command."""

import sys

from .cli import main

if __name__ == "__main__":      # not on import (Sphinx's autosummary imports every module)
    sys.exit(main())
