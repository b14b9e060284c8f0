"""The README's command table and exit statuses say what the CLI does (docs as tests)."""

import re
from pathlib import Path

from harness import exit_codes
from harness.cli import cli

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_every_command_in_the_readme_table_exists():
    table = README.split("## Commands", 1)[1].split("\n\n`--backend", 1)[0]
    named = set(re.findall(r"`harness ([a-z]+)", table))
    assert named and named <= set(cli.commands), named - set(cli.commands)


def test_the_readme_lists_every_exit_status():
    table = README.split("| exit status | meaning |", 1)[1].split("\n\n", 1)[0]
    listed = {int(n) for n in re.findall(r"^\| (\d+) \|", table, flags=re.M)}
    codes = {v for k, v in vars(exit_codes).items() if k.isupper()}
    assert listed == codes
