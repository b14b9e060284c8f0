"""The README's promises that can be run: its Python API example runs as written, the files it
points to exist at the root, and its command table and exit statuses say what the CLI does."""

import re
from pathlib import Path

import yaml

from harness import exit_codes
from harness.cli import cli

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _python_block(section: str) -> str:
    body = README.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", body, flags=re.S)
    assert len(blocks) == 1, f"one Python example under '{section}'"
    return blocks[0]


def test_the_python_api_example_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(_python_block("The Python API"), "README.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert (tmp_path / "example.sqlite").is_file()  # where the example says
    assert namespace["trial"]["status"] == "ok" and namespace["result"]["recognized"] == "cylinder"
    assert out.startswith("ok ") and "recognised as cylinder" in out


def test_licence_and_citation_are_at_the_root_and_cite_the_paper():
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["cff-version"].startswith("1.2") and citation["license"] == "MIT"
    assert citation["authors"] and citation["title"]
    paper = citation["references"][0]
    assert paper["title"] == "Object Shape Reconstruction Based On The Object Manipulation"
    assert paper["authors"]
    assert "../shared" not in README  # the README points at nothing outside the repository



def test_every_command_in_the_readme_table_exists():
    table = README.split("## Commands", 1)[1].split("\n\n`--backend", 1)[0]
    named = set(re.findall(r"`harness ([a-z]+)", table))
    assert named and named <= set(cli.commands), named - set(cli.commands)


def test_the_readme_lists_every_exit_status():
    table = README.split("| exit status | meaning |", 1)[1].split("\n\n", 1)[0]
    listed = {int(n) for n in re.findall(r"^\| (\d+) \|", table, flags=re.M)}
    codes = {v for k, v in vars(exit_codes).items() if k.isupper()}
    assert listed == codes
