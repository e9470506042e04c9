"""``python -m frachybrid``: the same as the ``frachybrid`` command."""

import sys

from frachybrid.cli import main

if __name__ == "__main__":
    sys.exit(main())
