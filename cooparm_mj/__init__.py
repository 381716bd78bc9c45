"""The MuJoCo side of cooparm: plant, sensors, observer, simulation loop, dm_control environment,
Rerun logging and the command line.

The models here are small (6x6 solves, a few hundred degrees of freedom): BLAS threads only add
contention, and in a sweep with one process per core they oversubscribe it. Unless the user set
them, the thread counts are pinned to one before numpy is first imported.
"""

import os as _os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
