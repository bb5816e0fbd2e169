"""The README starts with the two quick-start command lines, and CI runs the second."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _quick_start() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = text.split("```bash\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.strip()]


def test_readme_opens_with_install_and_test_lines() -> None:
    lines = _quick_start()
    assert len(lines) == 2
    main, tests = lines
    assert main.startswith("pip install ") and "ewfc " in main
    assert tests.startswith("pip install ") and "cargo test" in tests and "pytest" in tests


def test_ci_runs_the_readme_test_line_verbatim() -> None:
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert _quick_start()[1] in ci
