"""``python -m drill_env``: see :mod:`drill_env.cli`."""

import sys

from drill_env.cli import main

sys.exit(main())
