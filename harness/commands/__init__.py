"""The command groups of ``harness``, one module each (``harness.cli`` adds every command with one
line): ``run`` (trial, grasp), ``records`` (trials, show), ``models`` (enroll, objects, forget,
recognize), ``bench`` and ``sensors``; ``options`` holds the flags several of them share.

To add a command, write it as a click command in a module of its own (or the group it belongs
to) and add one ``cli.add_command(...)`` line to ``harness/cli.py``.
"""
