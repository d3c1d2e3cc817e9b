"""dgrasp: headless PyBullet experiments on grasping objects that move along deterministic paths."""

import os

# One BLAS thread per process: trials are many small numpy problems, run one per core; multi-threaded BLAS only
# contends (2 worker processes give 1.9x with this, 1.4x without). Set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
