"""``python -m reorient``: see :mod:`reorient.cli`."""

import sys

from reorient.cli import main

sys.exit(main())
