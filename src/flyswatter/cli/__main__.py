"""``python -m flyswatter.cli``: the same command line as the ``flyswatter`` script."""

import sys

from flyswatter.cli import main

sys.exit(main())
