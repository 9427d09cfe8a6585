"""``python -m puma_pin``: the same as the ``puma-pin`` command."""

import sys

from .cli import main

sys.exit(main())
