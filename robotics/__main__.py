"""``python -m robotics``: see :mod:`robotics.experiments.cli`."""

import sys

from robotics.experiments.cli import main

if __name__ == "__main__":
    sys.exit(main())
