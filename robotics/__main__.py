"""``python -m robotics``: see :mod:`robotics.experiments.cli`."""

import sys

from robotics.experiments.cli import main

sys.exit(main())
