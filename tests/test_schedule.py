"""The scheduled nightly is ready to use: the workflow's and the README's cron commands are valid
`harness nightly` command lines, on a valid cron schedule."""

import re
import shlex
from pathlib import Path

import click
import pytest

from harness.nightly.command import nightly

ROOT = Path(__file__).resolve().parents[1]
CRON_FIELD = re.compile(r"^(\*|\d+(-\d+)?)(/\d+)?(,(\*|\d+(-\d+)?)(/\d+)?)*$")


def parses(command: str) -> click.Context:
    """Parse a shell line's `harness nightly ...` part as the CLI would (expressions of the CI's
    own, ${{ ... }}, stand for a path)."""
    command = re.sub(r"\$\{\{[^}]*\}\}", "/tmp", command)
    words = shlex.split(command)
    start = words.index("nightly") + 1
    end = next((i for i, w in enumerate(words) if i >= start and w in (">>", ">", "&&", "|", "2>&1")), len(words))
    return nightly.make_context("nightly", words[start:end])


def valid_cron(expression: str) -> bool:
    fields = expression.split()
    return len(fields) == 5 and all(CRON_FIELD.match(f) for f in fields)


def test_the_workflow_runs_a_valid_nightly_on_a_schedule():
    yaml = pytest.importorskip("yaml")
    workflow = yaml.safe_load((ROOT / ".github/workflows/nightly.yml").read_text())
    triggers = workflow.get("on", workflow.get(True))  # YAML 1.1 reads the key `on` as True
    assert all(valid_cron(item["cron"]) for item in triggers["schedule"])
    runs = [s["run"] for s in workflow["jobs"]["nightly"]["steps"] if "harness nightly" in s.get("run", "")]
    assert len(runs) == 1
    ctx = parses(runs[0])
    assert ctx.params["seeds"] >= 2 and ctx.params["out_dir"] == "reports/nightly"


def test_the_readme_documents_a_crontab_line_that_parses():
    lines = [line for line in (ROOT / "README.md").read_text().splitlines() if "harness nightly" in line
             and valid_cron(" ".join(line.split()[:5]))]
    assert lines, "README has no crontab line for the nightly"
    ctx = parses(lines[0].split(None, 5)[5])
    assert ctx.params["noise"] and ctx.params["seeds"] >= 2


def test_a_typo_in_a_scheduled_command_would_be_caught():
    with pytest.raises(click.UsageError):
        parses("harness nightly --seed 3")
