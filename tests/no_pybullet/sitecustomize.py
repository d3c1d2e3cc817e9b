"""On PYTHONPATH (as `make test-fast` puts it), this makes `import pybullet` fail in every process it starts, workers
included: the tests that need no simulator prove they need none."""

import importlib.abc
import sys

BLOCKED = ("pybullet", "pybullet_data", "pybullet_utils", "pybullet_envs")


class NoPyBullet(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"{name} is blocked: this run proves the tests need no simulator")
        return None


sys.meta_path.insert(0, NoPyBullet())
