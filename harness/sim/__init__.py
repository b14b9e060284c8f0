"""The ``sim`` backend: the SDH2 in PyBullet with ray-cast tactile pads.

PyBullet prints a build banner on stderr when it is imported; it is imported here once with
stderr silenced, so that a command's stderr carries only what the harness has to say.
"""

import os
import sys


def _import_quietly():
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, ValueError, OSError):
        import pybullet  # noqa: F401  (no real stderr to silence, e.g. under a test runner)
        return
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            import pybullet  # noqa: F401
    finally:
        os.dup2(saved, fd)
        os.close(saved)


_import_quietly()
