"""``python -m hoplib.cli``: the ``hoplib`` console script."""

import sys

from hoplib.cli import main

sys.exit(main())
