"""dgrasp: headless PyBullet experiments on grasping objects that move along deterministic paths.

The packages are layers; each one's docstring says what it owns and what it may import (tests/test_architecture.py
holds them to it). Shared modules, which any package may import and which import only one another: errors,
failures, files, jobs, registry, stats. Applications, which may import anything: reproduce, __main__.
"""

import os

# One BLAS thread per process: trials are many small numpy problems, run one per core; multi-threaded BLAS only
# contends (2 worker processes give 1.9x with this, 1.4x without). Set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
