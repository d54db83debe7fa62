"""`python -m macob`: the `macob` command."""

import sys

from macob.launcher import main

sys.exit(main())
