"""The README's Python example runs, and prints the documented flutter and LCO numbers."""
import re
import subprocess
import sys
from pathlib import Path

import wing_sim

README = Path(__file__).resolve().parent.parent / "README.md"


def readme_example() -> str:
    text = README.read_text()
    section = text[text.index("## Python API"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_example_runs_and_reports_the_known_numbers():
    code = readme_example()
    assert len(code.strip().splitlines()) <= 10
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "flutter 32.656 m/s, 22.07 rad/s" in out  # docs/flutter_results.md
    twist = float(re.search(r"tip twist ([0-9.]+) deg at ([0-9.]+) Hz", out).group(1))
    assert abs(twist - 7.87) < 0.01  # the 36 m/s LCO of the fixed-step run: 7.867 deg


def test_public_names_resolve_and_import_wing_sim_is_cheap():
    for name in wing_sim.__all__:
        assert getattr(wing_sim, name) is not None, name
    probe = "import sys, wing_sim; print(sorted(m for m in ('numba', 'scipy', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
