"""`python -m hrsf_drake.ssm --explain --method M`: the command line of `hrsf_drake.diagrams.ssm_terms`.

An entry point only (nothing imports it): the S_p formulas of the package stay free of Drake, and the
explanation, which builds the method's Diagram, lives in the diagrams layer.
"""

import sys

from hrsf_drake.diagrams.ssm_explain import main

sys.exit(main())
