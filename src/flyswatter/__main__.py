"""``python -m flyswatter``: the same command line as the ``flyswatter`` script."""

import sys

from flyswatter.cli import main

if __name__ == "__main__":
    sys.exit(main())
