"""Memory of a long flight: peak RSS of ``fxtsym simulate --duration 3600`` at the default log rate.

Target: <= 500 MB peak RSS, memory independent of the duration (fxtsym 0.1.0 needed
7.5 GB: the whole trajectory was kept and written as CSV and NPZ).  Each run is a child process
(``resource.getrusage(RUSAGE_SELF).ru_maxrss`` measured inside it, at its end); a 10 s flight is
measured in the same run as the baseline, so the difference is what the duration costs.
Everything is the default of ``fxtsym simulate`` (figures, step-halving check, 100 Hz log); only
the output folder is a temporary one.  Usage: ``.venv/bin/python bench/bench_memory.py [DURATION]``.
"""
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TARGET_MB = 500.0

CHILD = r"""
import json, resource, sys
from fxtsym.cli import main
rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def run(duration, out):
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", CHILD, "simulate", "--duration", str(duration), "--out", str(out),
                        "--generated", str(REPO / "generated"), "--quiet"], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"simulate --duration {duration} failed:\n{r.stderr[-3000:]}")
    res = json.loads(r.stdout.strip().splitlines()[-1])
    res["wall_s"] = wall
    res["files_mb"] = sum(p.stat().st_size for p in Path(out).iterdir()) / 1e6
    return res


def main():
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 3600.0
    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-mem-") as td:
        base = run(10.0, Path(td) / "short")
        long_ = run(duration, Path(td) / "long")
    print("fxtsym simulate, default log rate (100 Hz), figures and step check on; peak RSS per child process:")
    print(f"  --duration 10      : {base['rss_mb']:7.1f} MB peak RSS, {base['wall_s']:6.1f} s wall, "
          f"{base['files_mb']:7.1f} MB written")
    print(f"  --duration {duration:<7g} : {long_['rss_mb']:7.1f} MB peak RSS, {long_['wall_s']:6.1f} s wall, "
          f"{long_['files_mb']:7.1f} MB written")
    print(f"  growth with the duration: {long_['rss_mb'] - base['rss_mb']:+.1f} MB for "
          f"{duration - 10:g} s more flight")
    ok = long_["rss_mb"] <= TARGET_MB
    print(f"  target <= {TARGET_MB:g} MB peak RSS: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
