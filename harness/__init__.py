"""harness: an experiment harness for tactile in-hand manipulation with the Schunk SDH2.

The library API the CLI wraps: ``harness.session.open_hand`` (a ``Hand`` of any backend),
``harness.grasp.run_grasp`` (Algorithm 1's grasp phase), ``harness.spec`` (frozen specs).
"""

__version__ = "0.1.0"
