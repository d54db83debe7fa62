"""`python -m macob`: the `macob` command."""

import sys

from macob.cli import main

sys.exit(main())
