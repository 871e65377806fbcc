"""``python -m taichi_sph``: see :mod:`taichi_sph.cli`."""

import sys

from .cli import main

sys.exit(main())
