"""The console script and ``python -m harness.cli_entry ...``: Ctrl-C is taken before the CLI's
modules are imported, so a press during start-up exits 130 without a traceback."""

import sys

from harness import exit_codes, interrupt


def run() -> None:
    """Console-script entry point."""
    interrupt.install()
    try:
        from harness.cli import main
    except KeyboardInterrupt:
        print("harness: interrupted", file=sys.stderr)
        sys.exit(exit_codes.INTERRUPTED)
    sys.exit(main(sys.argv[1:]))


if __name__ == "__main__":
    run()
