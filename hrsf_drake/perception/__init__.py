"""Perception: the paper's four deep-learning methods, their 3D extraction and their output type.

The networks run on the CPU with torch. On a machine whose cores are shared, OpenMP threads that
spin while they wait for each other can make a 25 ms inference take a second; the passive wait
policy avoids that. It must be set before torch loads its OpenMP runtime, so it is set here, before
any module of this package imports torch (a value already in the environment is kept).
"""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
