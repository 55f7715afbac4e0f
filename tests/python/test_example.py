# docs/python_example.py (and so the notebook made from it) runs on the real scans of ../shared and
# writes what it says: per-region code lengths of both scans, an SVG, and a render of each.
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

root = Path(__file__).resolve().parents[2]
shared = Path(os.environ.get("LEDVAE_SHARED_DIR", root.parent / "shared"))


@pytest.mark.skipif(not (shared / "data" / "scans" / "james.obj").exists(), reason="../shared/data/scans absent")
def test_the_documented_example_registers_encodes_and_plots_the_real_scans(tmp_path):
    r = subprocess.run([sys.executable, str(root / "docs" / "python_example.py"), str(tmp_path)], capture_output=True, text=True,
                       env={**os.environ, "LEDVAE_SHARED_DIR": str(shared)})
    assert r.returncode == 0, r.stdout + r.stderr
    rows = [line for line in r.stdout.splitlines() if re.match(r"^ *[a-z]+: james +[0-9.]+ +meshmonk +[0-9.]+$", line)]
    assert len(rows) == 12, r.stdout
    assert "surface distance median" in r.stdout
    svg = (tmp_path / "codes.svg").read_text()
    assert svg.count("<rect") == 24
    if os.environ.get("DISPLAY"):
        for name in ["james", "meshmonk"]:
            assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
