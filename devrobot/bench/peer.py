"""What every peer-driver script starts with: the arguments and CPU pinning.

The side-by-side benchmarks run each peer (pyCub, somoclu) in its own interpreter and venv with
a small driver script; `PEER_PREAMBLE` is the start those scripts share. It reads the JSON
arguments from argv[1] into `args` and pins every thread of the process to `args["cpu"]`
*before* the peer is imported, so that threads the peer starts inherit the core.
`run_peer_script` runs such a script and reads back its one line of JSON results.
"""

import json
import os
import subprocess

PEER_PREAMBLE = r"""
import json, os, sys, time

args = json.loads(sys.argv[1])


def pin(cpu):
    if cpu is None or not hasattr(os, "sched_setaffinity"):
        return 0
    tids = [int(t) for t in os.listdir("/proc/self/task")]
    for tid in tids:
        try:
            os.sched_setaffinity(tid, {cpu})
        except OSError:
            pass
    return len(tids)


pin(args["cpu"])  # before the imports: threads they start inherit the core
"""


def run_peer_script(
    python, script: str, args: dict, *, cwd, mark: str, timeout: float, env: dict | None = None
) -> tuple[dict | None, str]:
    """Run `script` (source text starting with `PEER_PREAMBLE`) in interpreter `python`.

    `args` go to the script as JSON in argv[1]; the script prints one line `mark` + JSON.
    `env`: extra environment variables (the user site and PYTHONPATH are always cut off, so the
    peer sees only its own venv). Returns (that JSON, "") or (None, why it did not run), the
    reason naming the interpreter and ending with the last lines the peer printed.
    """
    full_env = {**os.environ, "PYTHONNOUSERSITE": "1", **(env or {})}
    full_env.pop("PYTHONPATH", None)
    try:
        proc = subprocess.run(
            [str(python), "-c", script, json.dumps(args)], cwd=cwd, env=full_env,
            capture_output=True, text=True, timeout=timeout,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return None, f"{python}: the peer did not finish within {timeout:.0f} s"
    except OSError as exc:
        return None, f"cannot start {python}: {exc}"
    for line in proc.stdout.splitlines():
        if line.startswith(mark):
            return json.loads(line[len(mark) :]), ""
    tail = "\n".join((proc.stderr or proc.stdout).strip().splitlines()[-12:]) or "(no output)"
    return None, f"{python}: exit status {proc.returncode}:\n{tail}"
