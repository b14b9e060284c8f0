"""The exit statuses of ``harness``, for scripts (the README's table lists the same).

A trial that ran but did not end ``ok`` has its own status, so a script can tell "the input was
refused, nothing happened" from "the trial happened, is stored, and went wrong".
"""

OK = 0
#: Bad input or a hand that failed before a trial began: one line ``harness: error: ...``,
#: nothing stored. Also the nightly's verdict when it found a regression.
REFUSED = 1
#: A usage error (a missing or malformed flag), as click reports it.
USAGE = 2
#: The trial ran and is stored, but ended ``error``, ``dropped`` or ``aborted``; its record is
#: printed as for an ``ok`` trial.
TRIAL_NOT_OK = 3
#: Ctrl-C (SIGINT), wherever it landed; a trial under way is stored as ``aborted``.
INTERRUPTED = 130
