"""Opening a hand for a command: resolve the spec, load the backend lazily, construct it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from harness import backends
from harness.hand import Hand
from harness.spec import TrialSpec, load_trial_spec


def resolve_spec(config_path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> TrialSpec:
    """Defaults, then the TOML file, then flag overrides (dotted keys)."""
    return load_trial_spec(config_path, overrides)


def open_hand(backend: str, spec: TrialSpec, seed: int, **options: Any) -> Hand:
    """A hand of the named backend, ready for a trial; use it as a context manager."""
    cls = backends.load(backend)
    return cls.open(spec, seed, **options)
