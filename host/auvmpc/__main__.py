"""``python -m auvmpc``: see :mod:`auvmpc.cli`."""

import sys

from .cli import main

sys.exit(main())
