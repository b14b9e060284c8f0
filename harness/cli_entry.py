"""The console script and ``python -m harness.cli_entry ...``: Ctrl-C is taken before the CLI's
modules are imported, so a press during start-up exits 130 without a traceback."""

import os
import sys

from harness import exit_codes, interrupt


def run() -> None:
    """Console-script entry point."""
    interrupt.install()
    try:
        from harness.cli import main
    except BaseException as exc:
        # trimesh's optional imports catch BaseException, so a press there can surface as
        # another error a moment later; the handler remembers the press (``interrupt.pressed``)
        if not (isinstance(exc, KeyboardInterrupt) or interrupt.pressed()):
            raise
        print("harness: interrupted", file=sys.stderr)
        _exit_interrupted()
    status = main(sys.argv[1:])
    if status == exit_codes.INTERRUPTED:
        _exit_interrupted()
    sys.exit(status)


def _exit_interrupted() -> None:
    """Exit 130 now. A ``KeyboardInterrupt`` that passed through a C extension's embedded Python
    (``PyRun_String``) on its way to us makes the interpreter end by re-raising SIGINT at exit,
    whatever status we give; everything is stored and flushed here, so skip that finalisation."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(exit_codes.INTERRUPTED)


if __name__ == "__main__":
    run()
