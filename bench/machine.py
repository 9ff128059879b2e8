"""Machine information and result files shared by the benchmark scripts in bench/."""
from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def machine_info() -> dict:
    """CPU, cores, load and library versions at the time of the run."""
    import numpy
    import scipy

    info = {"date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "python": platform.python_version(),
            "platform": platform.platform(), "cpu_count": os.cpu_count(), "load_average": os.getloadavg(),
            "numpy": numpy.__version__, "scipy": scipy.__version__}
    try:
        import numba

        info["numba"] = numba.__version__
    except ImportError:
        pass
    try:
        model = [l.split(":", 1)[1].strip() for l in Path("/proc/cpuinfo").read_text().splitlines() if l.startswith("model name")]
        info["cpu"] = model[0] if model else platform.processor()
    except OSError:
        info["cpu"] = platform.processor()
    try:
        info["git_commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                            cwd=RESULTS.parent.parent).stdout.strip()
    except OSError:
        pass
    return info


def stats_ms(values_s) -> dict:
    """p50 / p99 / max of durations given in seconds, in ms (None for an empty sample)."""
    import numpy as np

    v = 1e3 * np.asarray(values_s, dtype=float)
    if v.size == 0:
        return {"p50": None, "p99": None, "max": None}
    p50, p99, pmax = np.percentile(v, [50, 99, 100])
    return {"p50": round(float(p50), 4), "p99": round(float(p99), 4), "max": round(float(pmax), 4)}


def write_result(name: str, data: dict) -> Path:
    """Write bench/results/<name>.json (with machine info) and return its path."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps({"machine": machine_info(), **data}, indent=2, default=float) + "\n")
    return path


def add_labelled_result(path, label: str, result: dict) -> Path:
    """Store `result` under `label` in the JSON file at `path` (other labels, e.g. a before/after
    pair measured in separate runs, are kept) and return the path."""
    path = Path(path)
    data = json.loads(path.read_text()) if path.exists() else {}
    data[label] = result
    path.write_text(json.dumps(data, indent=1) + "\n")
    return path
