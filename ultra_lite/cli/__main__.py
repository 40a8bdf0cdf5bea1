"""``python -m ultra_lite.cli``: the ``ultra-lite`` command."""

import sys

from ultra_lite.cli import main

sys.exit(main())
