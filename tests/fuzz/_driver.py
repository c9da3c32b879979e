"""Runs fuzz cases through ``kgp.cli._run`` in one process and records how each ended.

Usage: ``python _driver.py CASES.json RESULTS.jsonl``. CASES is a list of
``{"id": str, "argv": [str, ...]}``. For every case a ``{"id", "start": true}``
line is written first, then the result: exit code, stdout/stderr (cut), wall
time [s] and the process's peak resident memory so far [MiB]. A crash of this
process (a segfault in a native reader) leaves the start line of the case
that caused it as the last line, so the test can name it.

One process for all cases: a subprocess per case would cost ~2 s of imports
each, and a native crash here cannot take pytest down with it.
"""

from __future__ import annotations

import contextlib
import io
import json
import resource
import sys
import time


def main(cases_path: str, results_path: str) -> None:
    from kgp.cli import _run

    cases = json.loads(open(cases_path, encoding="utf-8").read())
    with open(results_path, "a", encoding="utf-8") as results:
        for case in cases:
            results.write(json.dumps({"id": case["id"], "start": True}) + "\n")
            results.flush()
            out, err = io.StringIO(), io.StringIO()
            began = time.perf_counter()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = _run(case["argv"])
                except BaseException as exc:  # noqa: BLE001 - the test reports it
                    code = f"raised {exc.__class__.__name__}: {exc}"[:500]
            seconds = time.perf_counter() - began
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            results.write(json.dumps({"id": case["id"], "code": code, "out": out.getvalue()[-3000:],
                                      "err": err.getvalue()[-5000:], "seconds": seconds, "peak_mib": peak}) + "\n")
            results.flush()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
    sys.stdout.flush()
    sys.stderr.flush()
    import os

    os._exit(0)  # OMPL's nanobind teardown prints "leaked" lines otherwise
