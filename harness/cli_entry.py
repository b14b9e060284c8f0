"""``python -m harness.cli_entry ...``: the command line as a module (for subprocess tests)."""

from harness.cli import run

if __name__ == "__main__":
    run()
