"""``python -m inspro.cli``: the ``inspro`` command."""

import sys

from . import main

sys.exit(main())
