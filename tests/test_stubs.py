"""The hand-written stubs of ewfc._core agree with the built module."""

from __future__ import annotations

import subprocess
import sys


def test_stubtest_finds_no_mismatch() -> None:
    run = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "ewfc._core"], capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Success" in run.stdout
