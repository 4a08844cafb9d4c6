"""`python -m hrsf_drake.coverage [--scenario_name N] [--out map.png]`: the command line of
`hrsf_drake.diagrams.coverage_maps` (an entry point only: nothing imports it, so the floor-grid maths
of the package stays free of the Diagrams it needs to place the hull and the camera)."""

import sys

from hrsf_drake.diagrams.coverage_maps import main

sys.exit(main())
