"""What every peer-driver script starts with: the arguments and CPU pinning.

The side-by-side benchmarks run each peer (pyCub, somoclu) in its own interpreter and venv with
a small driver script; `PEER_PREAMBLE` is the start those scripts share. It reads the JSON
arguments from argv[1] into `args` and pins every thread of the process to `args["cpu"]`
*before* the peer is imported, so that threads the peer starts inherit the core.
"""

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
