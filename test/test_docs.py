"""The README and docs/ as a user of the repository reads them: short, linked, without history."""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = [README, ROOT / "bags" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# Where a user reads the product: its docs and its code (tests and tools may name history).
PRODUCT = ["README.md", "docs", "bags/README.md", "chatter_monitor", "msg_adapters", "bench",
           "validation", "config", "Makefile"]
HISTORY = r"[Ii]ssue [0-9]+|[0-9]{4}-[0-9]{2}-[0-9]{2}, [0-9]{1,2}:[0-9]{2}|\.\./shared"


def _anchors(markdown: Path) -> set[str]:
    """GitHub's anchors of a Markdown file's headings."""
    found = set()
    for line in markdown.read_text().splitlines():
        heading = re.match(r"^#{1,6}\s+(.*)", line)
        if heading:
            text = re.sub(r"[^\w\- ]", "", heading.group(1).strip().lower())
            found.add(text.replace(" ", "-"))
    return found


def _links(markdown: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", markdown.read_text(), flags=re.DOTALL)
    return re.findall(r"\]\(([^)\s]+)\)", text)


def test_the_readme_is_at_most_12_kb():
    assert README.stat().st_size <= 12 * 1024


def test_the_readme_starts_with_the_two_commands():
    commands = [line.strip() for line in README.read_text().splitlines()[:6] if line.strip()]
    assert [c for c in commands if c.startswith("make")][:2] == ["make demo", "make test"]
    assert commands.index("make demo") <= 1


@pytest.mark.parametrize("markdown", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_resolves_inside_the_repository(markdown: Path):
    bad = []
    for target in _links(markdown):
        if re.match(r"[a-z]+:", target):
            bad.append(f"external link {target}")
            continue
        path, _, fragment = target.partition("#")
        dest = (markdown.parent / path).resolve() if path else markdown.resolve()
        if not dest.is_relative_to(ROOT) or not dest.exists():
            bad.append(f"{target} does not resolve inside the repository")
        elif fragment and dest.suffix == ".md" and fragment not in _anchors(dest):
            bad.append(f"{target}: no heading #{fragment}")
    assert not bad, bad


def test_no_history_in_the_product():
    grep = subprocess.run(["git", "grep", "-n", "-I", "-E", HISTORY, "--", *PRODUCT],
                          cwd=ROOT, capture_output=True, text=True, check=False)
    assert grep.returncode in (0, 1), grep.stderr
    assert grep.stdout == ""
