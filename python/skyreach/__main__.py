"""``python -m skyreach``: the same as the ``skyreach`` command."""

import sys

from .cli import main

sys.exit(main())
