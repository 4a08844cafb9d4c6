"""`python -m hrsf_drake.iso15066`: the command line of `hrsf_drake.iso15066.cli`."""

import sys

from hrsf_drake.iso15066.cli import main

sys.exit(main())
