"""References in the code and READMEs point at sections of docs/ that exist, never outside."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# e.g. (docs/study.md, "World") or docs/engine.md, "Time", "Slices and runs"
REFERENCE = re.compile(r'docs/([\w-]+\.md),?\s+((?:"[^"]+"(?:,\s*)?)+)')


def _tracked_files() -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    return [ROOT / f for f in out if f.endswith((".py", ".md", ".toml")) and (ROOT / f).exists()]


def _headings(page: Path) -> set[str]:
    return {m.group(1).strip() for m in re.finditer(r"^#+\s+(.+)$", page.read_text(), re.M)}


def test_every_docs_reference_names_an_existing_section() -> None:
    found = 0
    for path in _tracked_files():
        text = re.sub(r"\s+", " ", path.read_text(errors="replace"))
        for match in REFERENCE.finditer(text):
            page = ROOT / "docs" / match.group(1)
            assert page.exists(), f"{path.relative_to(ROOT)} cites missing {page.name}"
            for section in re.findall(r'"([^"]+)"', match.group(2)):
                assert section in _headings(page), (
                    f"{path.relative_to(ROOT)} cites section {section!r} of {page.name}, "
                    f"which has only {sorted(_headings(page))}"
                )
                found += 1
    assert found >= 10  # the code does cite the docs


def test_nothing_points_outside_the_repository() -> None:
    for path in _tracked_files():
        rel = path.relative_to(ROOT)
        if rel.parts[0] == "tests":
            continue
        text = path.read_text(errors="replace")
        assert "shared/" not in text, f"{rel} refers to a file outside the repository"
        assert not re.search(r"\bspec §", text), f"{rel} cites the team's spec, not the docs"
