"""The README and docs stand on their own: local links resolve, nothing points outside the
repository, and the set-up stays two commands (install + main job, the test suite)."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files", "--", *patterns], cwd=ROOT, capture_output=True, text=True
    )
    if out.returncode != 0:  # not a git checkout (e.g. an sdist): read the tree
        return [p for pat in patterns for p in ROOT.glob(pat)]
    return [ROOT / line for line in out.stdout.splitlines()]


def test_readme_links_the_architecture_and_every_local_link_resolves():
    text = README.read_text()
    assert "(docs/architecture.md)" in text
    for doc in [README, *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#]+)\)", doc.read_text()):
            if "://" not in target:
                assert (doc.parent / target).exists(), f"{doc.name} links {target}"


def test_nothing_in_the_docs_or_code_points_outside_the_repository():
    """Measured records (perception/models/eval/*.json, the checkpoint) keep where they were
    measured; what people read and run must not send them outside the checkout."""
    files = _tracked("*.md", "*.py", "*.toml", "*.sh", ".ci/*")
    assert len(files) > 50
    bad = []
    for path in files:
        if path.is_file():
            for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                if re.search(r"\.\./shared|/work/|shared/DESIGN|shared/reference", line):
                    if path.name != "test_readme.py":
                        bad.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert bad == []


def test_setup_is_two_commands():
    section = README.read_text().split("## Fresh machine", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```\n(.*?)```", section, flags=re.S)
    assert [b.strip() for b in blocks] == [
        'python3 -m pip install -e ".[all]" && silsim run',
        "python3 -m pytest -q",
    ]
