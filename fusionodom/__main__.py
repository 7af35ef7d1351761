"""``python -m fusionodom``."""

import sys

from fusionodom.cli.main import main

sys.exit(main())
