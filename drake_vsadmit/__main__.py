"""``python -m drake_vsadmit`` = the ``vsadmit`` command."""

import sys

from drake_vsadmit.cli import main

sys.exit(main())
