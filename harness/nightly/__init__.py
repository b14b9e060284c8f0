"""The nightly regression: every selected object x seed x noise level as one trial, run by an
executor (``local`` process pool or ``ray``), stored by the parent, reported and compared with a
baseline. ``harness nightly`` is a thin shell over ``run_nightly``."""
