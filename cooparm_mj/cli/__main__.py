"""``python -m cooparm_mj.cli``: the ``cooparm`` command."""

import sys

from cooparm_mj.cli import main

sys.exit(main())
