"""The lazy backend registry: a backend is imported only when a command asks for it by name.

Backends are classes implementing ``harness.hand.Hand``, registered under the entry-point group
``harness.backends`` (``name = "module:Class"``), like python-can's interfaces. The project's
own backends are also listed here, so a source checkout works without being installed. An
import failure (PyBullet or a CAN library missing) becomes one ``BackendError`` naming the
backend, so ``harness enroll`` and the other database commands never load either.
"""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points

from harness.errors import BackendError

GROUP = "harness.backends"
BUILTIN = {"sim": "harness.sim.hand:SimHand", "real": "harness.real.backend:RealHand"}


def available() -> dict[str, str]:
    """Backend name -> "module:Class", built-in ones and installed entry points."""
    found = dict(BUILTIN)
    for ep in entry_points(group=GROUP):
        found[ep.name] = ep.value
    return found


def load(name: str) -> type:
    """The backend class registered as ``name`` (imported now, not before)."""
    known = available()
    if name not in known:
        raise BackendError(f"unknown backend {name!r}; installed backends: {', '.join(sorted(known))}")
    module_name, _, attr = known[name].partition(":")
    try:
        module = importlib.import_module(module_name)
        return getattr(module, attr)
    except ImportError as exc:
        raise BackendError(f"backend {name!r} cannot be loaded: {exc}") from None
    except AttributeError:
        raise BackendError(f"backend {name!r}: {module_name} has no {attr}") from None
