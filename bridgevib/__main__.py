"""``python -m bridgevib`` is the ``bridgevib`` command."""

import sys

from .cli import main

sys.exit(main())
