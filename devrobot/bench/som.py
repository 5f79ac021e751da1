"""SOM training speed on one core, side by side with the peers, as a ratio (issue 4).

`run_som_bench()` measures, pinned to one CPU (every thread of the process, restored after;
`devrobot.bench.sim.pinned_to_cpu`), BLAS limited to one thread (threadpoolctl), fastest of
`repeats` runs for every figure:

- `online`: `SOM(minisom_compatible=True).fit_with(data, initial, order)` against minisom 2.3.6
  ``MiniSom.train(data[order], epochs, use_epochs=True)`` from the same initial weights and the
  same sample order (minisom's per-epoch asymptotic decay, Gaussian, sigma = max(grid) / 2,
  learning rate 0.5). Same result: the final weights agree to 1e-10 (`max_abs_diff`).
  Target: ours >= 20x faster. Full size: 5000 x 16 uniform data, 9 x 12 map, 100 epochs
  (500,000 updates).
- `batch`: `SOM(algorithm="batch")` against somoclu 1.7.6 (dense CPU kernel, OpenMP on 1
  thread) on the same data, the same map, the same epochs and the same initial codebook,
  with the same neighbourhood schedule: Gaussian on the rectangular planar map, no cut-off
  (somoclu ``compactsupport=False``), radius linear from max(grid) / 2 to ~1. Ours is
  h = exp(-d^2 / sigma^2) with ``schedule="linear"``; somoclu's is
  exp(-d^2 / (2 (c r)^2)) with c = ``std_coeff`` = 1 / sqrt(2) and r linear from
  ``radius0`` to ``radiusN`` over epochs 0..E-1, so ``radiusN`` is set to our last sigma and
  both use the same radius every epoch. Both algorithms are then the same batch rule (ours in
  float64, somoclu in float32; the data and the initial codebook are float32 values, so both
  start from exactly the same numbers). Same result: the quantization errors of both final
  codebooks on the data (`qe_ours`, `qe_somoclu`, float64, exact distances) agree within 1 %
  (`same_quality`). The codebooks themselves agree to ~1e-6 after one epoch, but after a
  wide-radius epoch the units sit close together, a few samples are near ties between two
  units, and somoclu's float32 distances pick the other one: the maps then drift apart
  (`max_abs_diff` ~0.1 after 20+ epochs) while the quantization errors stay equal. Target: ours
  >= 10x faster. somoclu's time is its ``Somoclu.train`` call (which also finds the final
  best-matching units and the U-matrix, one extra winner pass); ours is ``fit_with``.

somoclu runs in a subprocess (its OpenMP runtime reads OMP_NUM_THREADS when it loads; the
child gets OMP_NUM_THREADS=1 and pins itself to the same core before importing anything):
the interpreter is ``somoclu_python`` if given, else $DEVROBOT_SOMOCLU_PYTHON, else this
interpreter when it can import somoclu, else ``.venv-peer-som/bin/python`` at the repository
root (see benchmarks/README.md for the install). Data and codebooks travel as .npy files in a
temp dir. minisom is imported in this process (it is in the test extras).

- `mrf`: `MRFSOM.fit` (the compiled kernel) on a 400-input skin: 20 x 20 binary taxels, random
  3 x 3 touches, 4 quadrant regions with a one-taxel overlap (8-neighbour taxel graph), 8 x 8
  hexagonal map, 100,000 samples x 24 epochs = 2.4 M updates (quick: 5,000 x 2). Its peer is
  our own numpy reference loop (``MRFSOM._fit(X, compiled=False)``, one sample at a time, every
  row renormalized after every update), timed in the same run on a 1-epoch fit of the same
  data (100,000 updates; quick: 5,000) next to the compiled 1-epoch fit: the ratio is theirs,
  and the two must give bit-identical weights and winners (`same_result`). The reference time
  of the whole workload (`reference_full_s`) is its time per update times the updates (its
  cost per update does not depend on the schedule). Target: the whole workload <= 10 s.

A peer that cannot run never makes the bench fail: its figure is then the recorded one
(minisom 54 us per update, somoclu 1.8 s for 5000 x 16, 9 x 12, 100 epochs; scaled linearly
with samples x epochs for other sizes), labelled "recorded, not measured", with the reason.
Targets are reported (`met`), never asserted here.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from importlib import metadata
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.bench.peer import PEER_PREAMBLE, run_peer_script
from devrobot.bench.sim import machine_info, pinned_to_cpu

ROOT = Path(__file__).resolve().parents[2]
PEER_VENV_PYTHON = ROOT / ".venv-peer-som" / "bin" / "python"
SOMOCLU_PYTHON_ENV = "DEVROBOT_SOMOCLU_PYTHON"

GRID = (9, 12)
N_FEATURES = 16
FULL = {"n_samples": 5000, "online_epochs": 100, "batch_epochs": 100, "repeats": 3,
        "mrf_samples": 100_000, "mrf_epochs": 24}  # fmt: skip
QUICK = {"n_samples": 1000, "online_epochs": 10, "batch_epochs": 20, "repeats": 1,
         "mrf_samples": 5000, "mrf_epochs": 2}  # fmt: skip
MRF_SKIN = {"side": 20, "touch": 3, "grid": (8, 8), "topology": "hexagonal", "overlap": 1}
TARGET_MRF_S = 10.0  # the 2.4 M-update MRF-SOM workload, compiled, on one core

TARGET_ONLINE_SPEEDUP = 20.0  # ours >= 20x faster than minisom 2.3.6
TARGET_BATCH_SPEEDUP = 10.0  # ours >= 10x faster than somoclu 1.7.6
SAME_RESULT_TOL = 1e-10  # max |w_ours - w_minisom|
QE_REL_TOL = 0.01  # |QE_ours / QE_somoclu - 1|: the batch maps are the same rule, see below
BATCH_RADIUS_END = 1.0  # our linear schedule's end value; the last radius is ~1
RECORDED = {
    "minisom_us_per_update": 54.0,
    "somoclu_s": 1.8,
    "somoclu_size": {"n_samples": 5000, "epochs": 100, "grid": list(GRID), "n_features": 16},
    "source": "recorded, not measured",
}
PEER_MARK = "SOMOCLU_JSON "

# Runs in the interpreter that has somoclu. Our own driver around somoclu's public API.
SOMOCLU_SCRIPT = (
    PEER_PREAMBLE
    + r"""import platform
from importlib import metadata

import numpy as np
import _somoclu_wrap  # the compiled extension itself: fail loudly if it was not built
import somoclu
from somoclu import train as somoclu_train

if not hasattr(somoclu_train, "wrap_train"):
    raise SystemExit("somoclu's compiled extension is missing (wrap_train not importable)")

data = np.load(os.path.join(args["tmp"], "data.npy"))
initial = np.load(os.path.join(args["tmp"], "initial.npy"))
rows, cols = args["grid"]
assert data.dtype == np.float32 and initial.dtype == np.float32


def train(epochs):
    som = somoclu.Somoclu(
        cols, rows, initialcodebook=initial.copy(), kerneltype=0, maptype="planar",
        gridtype="rectangular", compactsupport=False, neighborhood="gaussian",
        std_coeff=args["std_coeff"], verbose=0,
    )
    t = time.perf_counter()
    som.train(
        data, epochs=epochs, radius0=args["radius0"], radiusN=args["radiusN"],
        radiuscooling="linear", scale0=0.1, scaleN=0.01, scalecooling="linear",
    )
    return time.perf_counter() - t, som


train(2)  # warm-up (page faults, OpenMP start-up)
threads = pin(args["cpu"])  # again: threads started by the runtime
runs = []
best = None
for _ in range(args["repeats"]):
    wall, som = train(args["epochs"])
    runs.append(wall)
    if best is None or wall <= min(runs):
        best = som
codebook = np.asarray(best.codebook, dtype=np.float32).reshape(rows * cols, -1)
if not np.all(np.isfinite(codebook)) or np.array_equal(codebook, initial):
    raise SystemExit("somoclu did not train (codebook unchanged or not finite)")
np.save(os.path.join(args["tmp"], "codebook.npy"), codebook)
out = {
    "runs_s": runs,
    "threads": threads,
    "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
    "affinity": sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
    "extension": _somoclu_wrap.__file__,
    "versions": {
        "somoclu": metadata.version("somoclu"),
        "numpy": np.__version__,
        "python": platform.python_version(),
    },
}
print("SOMOCLU_JSON " + json.dumps(out), flush=True)
"""
)


# -- helpers -------------------------------------------------------------------------------------
def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def quantization_error(data: np.ndarray, codebook: np.ndarray, chunk: int = 1024) -> float:
    """Mean over the samples of min_i ||x - w_i||, float64, exact differences."""
    data = np.asarray(data, dtype=np.float64)
    codebook = np.asarray(codebook, dtype=np.float64).reshape(-1, data.shape[1])
    total = 0.0
    for start in range(0, data.shape[0], chunk):
        diff = data[start : start + chunk, None, :] - codebook[None, :, :]
        total += float(np.sqrt(np.einsum("nuk,nuk->nu", diff, diff)).min(axis=1).sum())
    return total / data.shape[0]


def make_problem(n_samples: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Uniform data in [0, 1)^16 (float32 values, held as float64), an initial codebook of
    distinct samples and one permutation of the samples (minisom reuses it every epoch)."""
    rng = np.random.default_rng(seed)
    data = rng.random((n_samples, N_FEATURES)).astype(np.float32).astype(np.float64)
    n_units = GRID[0] * GRID[1]
    initial = data[rng.choice(n_samples, n_units, replace=n_samples < n_units)].copy()
    order = rng.permutation(n_samples)
    return {"data": data, "initial": initial, "order": order}


def _best_of(fn, repeats: int) -> tuple[Any, list[float]]:
    """Run ``fn`` ``repeats`` times; the result of the fastest run and every run's seconds."""
    runs: list[float] = []
    best = None
    for _ in range(max(1, int(repeats))):
        t0 = time.perf_counter()
        out = fn()
        runs.append(time.perf_counter() - t0)
        if runs[-1] <= min(runs):
            best = out
    return best, runs


def _blas_one_thread():
    """Context manager limiting BLAS / OpenMP pools to one thread (a no-op without
    threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        from contextlib import nullcontext

        return nullcontext()
    return threadpool_limits(limits=1)


# -- online: ours vs minisom ---------------------------------------------------------------------
def _bench_online(problem: dict, epochs: int, repeats: int, peer: bool) -> dict:
    from devrobot.models.som import HAVE_NUMBA, SOM

    data, initial, order = problem["data"], problem["initial"], problem["order"]
    n_samples = data.shape[0]
    updates = n_samples * epochs
    sigma = max(GRID) / 2.0

    def ours_online():
        model = SOM(grid=GRID, sigma_start=sigma, epochs=epochs, minisom_compatible=True)
        return model.fit_with(data, initial, order)

    # warm-up on a tiny problem so numba's (cached) compilation is not timed
    SOM(grid=(2, 2), epochs=1, random_state=0).fit(data[:10])
    ours, ours_runs = _best_of(ours_online, repeats)
    out: dict[str, Any] = {
        "updates": updates,
        "epochs": epochs,
        "numba": HAVE_NUMBA,
        "ours_s": min(ours_runs),
        "ours_runs_s": ours_runs,
        "ours_us_per_update": min(ours_runs) / updates * 1e6,
        "target_speedup": TARGET_ONLINE_SPEEDUP,
        "qe_ours": quantization_error(data, ours.weights_),
    }
    why = "" if peer else "peers off (peer=False)"
    weights = None
    if peer:
        try:
            from minisom import MiniSom
        except ImportError as exc:
            why = f"minisom not importable: {exc}"
        else:

            def peer_online():
                reference = MiniSom(*GRID, N_FEATURES, sigma=sigma, learning_rate=0.5)
                reference._weights = initial.reshape(*GRID, N_FEATURES).copy()
                reference.train(data[order], epochs, use_epochs=True)
                return reference.get_weights().reshape(-1, N_FEATURES)

            weights, peer_runs = _best_of(peer_online, repeats)
    if weights is not None:
        difference = float(np.abs(weights - ours.weights_).max())
        out.update(
            minisom_measured=True,
            minisom_source="measured",
            minisom_s=min(peer_runs),
            minisom_runs_s=peer_runs,
            minisom_us_per_update=min(peer_runs) / updates * 1e6,
            max_abs_diff=difference,
            same_result=difference <= SAME_RESULT_TOL,
            qe_minisom=quantization_error(data, weights),
        )
    else:
        recorded = RECORDED["minisom_us_per_update"] * updates * 1e-6
        out.update(
            minisom_measured=False,
            minisom_source=RECORDED["source"],
            minisom_s=recorded,
            minisom_us_per_update=RECORDED["minisom_us_per_update"],
            why_not_measured=why,
            max_abs_diff=None,
            same_result=None,
            qe_minisom=None,
        )
    out["speedup"] = out["minisom_s"] / out["ours_s"]
    out["met"] = bool(out["speedup"] >= TARGET_ONLINE_SPEEDUP and out["same_result"] is not False)
    return out


# -- mrf: compiled kernel vs the numpy reference loop -------------------------------------------
def make_skin_problem(n_samples: int, seed: int = 0) -> dict[str, Any]:
    """Random 3 x 3 touches on a 20 x 20 binary taxel grid (CSR, n_samples x 400), the grid's
    4 quadrants as regions and its 8-neighbour taxel graph (the masks' one-taxel overlap)."""
    from scipy import sparse

    side, touch = MRF_SKIN["side"], MRF_SKIN["touch"]
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, side - touch + 1, n_samples)
    cols = rng.integers(0, side - touch + 1, n_samples)
    d_row, d_col = np.divmod(np.arange(touch * touch), touch)
    taxels = ((rows[:, None] + d_row) * side + cols[:, None] + d_col).ravel()
    indptr = np.arange(0, taxels.size + 1, touch * touch)
    X = sparse.csr_matrix((np.ones(taxels.size), taxels, indptr), shape=(n_samples, side**2))
    grid = np.arange(side * side).reshape(side, side)
    h = side // 2
    regions = {"q0": grid[:h, :h].ravel(), "q1": grid[:h, h:].ravel(),
               "q2": grid[h:, h:].ravel(), "q3": grid[h:, :h].ravel()}  # fmt: skip
    i, j = np.divmod(np.arange(side * side), side)
    adjacency = (np.abs(i[:, None] - i[None]) <= 1) & (np.abs(j[:, None] - j[None]) <= 1)
    np.fill_diagonal(adjacency, False)
    return {"X": X, "regions": regions, "adjacency": adjacency}


def _timed(fn, repeats: int) -> tuple[Any, list[float], list[float]]:
    """``_best_of`` that also records each run's CPU seconds of this process
    (``time.process_time``: time the scheduler gave other processes is not in it)."""
    cpu: list[float] = []

    def run():
        start = time.process_time()
        out = fn()
        cpu.append(time.process_time() - start)
        return out

    best, wall = _best_of(run, repeats)
    return best, wall, cpu


def _bench_mrf(n_samples: int, epochs: int, repeats: int) -> dict:
    from devrobot.models.mrf_som import HAVE_NUMBA, MRFSOM

    problem = make_skin_problem(n_samples)
    X = problem["X"]

    def model(n_epochs):
        return MRFSOM(grid=MRF_SKIN["grid"], regions=problem["regions"],
                      adjacency=problem["adjacency"], overlap=MRF_SKIN["overlap"],
                      topology=MRF_SKIN["topology"], epochs=n_epochs, random_state=0)  # fmt: skip

    model(1).fit(X[:50])  # warm-up: numba's (cached) compilation is not timed
    ours, ours_runs, ours_cpu = _timed(lambda: model(epochs).fit(X), repeats)
    updates = int(X.shape[0]) * epochs
    # side by side on the same 1-epoch fit: the reference loop, and the kernel again
    reference, reference_runs, reference_cpu = _timed(lambda: model(1)._fit(X, compiled=False), 1)
    same, same_runs, same_cpu = _timed(lambda: model(1).fit(X), repeats)
    reference_us = min(reference_runs) / X.shape[0] * 1e6
    same_us = min(same_runs) / X.shape[0] * 1e6
    identical = bool(np.array_equal(reference.weights_, same.weights_)
                     and np.array_equal(reference.predict(X), same.predict(X)))  # fmt: skip
    out: dict[str, Any] = {
        "n_samples": int(X.shape[0]),
        "n_features": int(X.shape[1]),
        "grid": list(MRF_SKIN["grid"]),
        "topology": MRF_SKIN["topology"],
        "touch": f"{MRF_SKIN['touch']}x{MRF_SKIN['touch']} on a {MRF_SKIN['side']}x"
        f"{MRF_SKIN['side']} taxel grid, 4 quadrant masks, overlap {MRF_SKIN['overlap']}",
        "epochs": epochs,
        "updates": updates,
        "numba": HAVE_NUMBA,
        "ours_s": min(ours_runs),
        "ours_runs_s": ours_runs,
        "ours_cpu_s": min(ours_cpu),
        "ours_us_per_update": min(ours_runs) / updates * 1e6,
        "target_s": TARGET_MRF_S,
        "reference_epochs": 1,
        "reference_updates": int(X.shape[0]),
        "reference_s": min(reference_runs),
        "reference_cpu_s": min(reference_cpu),
        "reference_us_per_update": reference_us,
        "ours_same_s": min(same_runs),
        "ours_same_runs_s": same_runs,
        "ours_same_cpu_s": min(same_cpu),
        "ours_same_us_per_update": same_us,
        "reference_full_s": reference_us * updates * 1e-6,
        "speedup": reference_us / same_us,
        "speedup_cpu": min(reference_cpu) / min(same_cpu),
        "same_result": identical,
        "max_abs_diff": float(np.abs(reference.weights_ - same.weights_).max()),
    }
    out["met"] = bool(out["ours_s"] <= TARGET_MRF_S and identical)
    return out


# -- batch: ours vs somoclu ----------------------------------------------------------------------
def _somoclu_candidates(explicit: str | os.PathLike | None) -> list[Path]:
    """Interpreters to try for somoclu, in order (see the module doc)."""
    if explicit is not None:
        return [Path(explicit)]
    if os.environ.get(SOMOCLU_PYTHON_ENV):
        return [Path(os.environ[SOMOCLU_PYTHON_ENV])]
    candidates = []
    if find_spec("somoclu") is not None:
        candidates.append(Path(sys.executable))
    if PEER_VENV_PYTHON.exists():
        candidates.append(PEER_VENV_PYTHON)
    return candidates


def run_somoclu(
    python: Path, data: np.ndarray, initial: np.ndarray, epochs: int, radius0: float,
    radius_end: float, repeats: int, cpu: int | None, timeout: float = 600.0,
) -> tuple[dict | None, str]:  # fmt: skip
    """somoclu's batch training in ``python`` (a subprocess); (result with its final
    ``codebook``, "") or (None, why it could not run)."""
    if not Path(python).exists():
        return None, f"no interpreter at {python}"
    with tempfile.TemporaryDirectory(prefix="somoclu-bench-") as tmp:
        np.save(Path(tmp) / "data.npy", np.ascontiguousarray(data, dtype=np.float32))
        np.save(Path(tmp) / "initial.npy", np.ascontiguousarray(initial, dtype=np.float32))
        args = {
            "tmp": tmp, "cpu": cpu, "grid": list(GRID), "epochs": int(epochs),
            "radius0": float(radius0), "radiusN": float(radius_end),
            "std_coeff": float(1.0 / np.sqrt(2.0)), "repeats": int(repeats),
        }  # fmt: skip
        result, why = run_peer_script(
            python, SOMOCLU_SCRIPT, args, cwd=tmp, mark=PEER_MARK, timeout=timeout,
            env={"OMP_NUM_THREADS": "1"},
        )  # fmt: skip
        if result is None:
            return None, f"somoclu: {why}"
        result["codebook"] = np.load(Path(tmp) / "codebook.npy").astype(np.float64)
        result["python"] = str(python)
        return result, ""


def _bench_batch(
    problem: dict, epochs: int, repeats: int, peer: bool, cpu: int | None,
    somoclu_python: str | os.PathLike | None,
) -> dict:  # fmt: skip
    from devrobot.models.som import SOM

    if epochs < 2:
        raise ValueError("the batch comparison needs >= 2 epochs (somoclu's linear cooling)")
    data, initial = problem["data"], problem["initial"]
    n_samples = data.shape[0]
    radius0 = max(GRID) / 2.0

    def ours_batch():
        model = SOM(grid=GRID, algorithm="batch", sigma_start=radius0,
                    sigma_end=BATCH_RADIUS_END, schedule="linear", epochs=epochs)  # fmt: skip
        return model.fit_with(data, initial)

    ours_batch()  # warm-up
    ours, ours_runs = _best_of(ours_batch, repeats)
    radius_end = float(ours.sigmas_[-1])  # somoclu reaches radiusN at its last epoch
    out: dict[str, Any] = {
        "epochs": epochs,
        "ours_s": min(ours_runs),
        "ours_runs_s": ours_runs,
        "target_speedup": TARGET_BATCH_SPEEDUP,
        "radius": [radius0, radius_end],
        "neighbourhood": "gaussian exp(-d^2 / r^2), rectangular planar map, no cut-off",
        "qe_initial": quantization_error(data, initial),
        "qe_ours": quantization_error(data, ours.weights_),
    }
    result, reasons = None, []
    if peer:
        candidates = _somoclu_candidates(somoclu_python)
        if not candidates:
            reasons.append(
                f"somoclu not importable here and no peer venv at {PEER_VENV_PYTHON} "
                "(see benchmarks/README.md)"
            )
        for python in candidates:
            result, why = run_somoclu(python, data, initial, epochs, radius0, radius_end,
                                      repeats, cpu)  # fmt: skip
            if result is not None:
                break
            reasons.append(why)
    else:
        reasons.append("peers off (peer=False)")
    if result is not None:
        codebook = result.pop("codebook")
        out.update(
            somoclu_measured=True,
            somoclu_source="measured",
            somoclu_s=min(result["runs_s"]),
            somoclu_runs_s=result["runs_s"],
            qe_somoclu=quantization_error(data, codebook),
            max_abs_diff=float(np.abs(codebook - ours.weights_).max()),
            somoclu=result,
        )
        out["qe_ratio"] = out["qe_ours"] / out["qe_somoclu"]
        out["same_quality"] = bool(abs(out["qe_ratio"] - 1.0) <= QE_REL_TOL)
    else:
        size = RECORDED["somoclu_size"]
        scale = (n_samples * epochs) / (size["n_samples"] * size["epochs"])
        out.update(
            somoclu_measured=False,
            somoclu_source=RECORDED["source"]
            + ("" if scale == 1.0 else f" (1.8 s scaled by samples x epochs: x {scale:.3g})"),
            somoclu_s=RECORDED["somoclu_s"] * scale,
            why_not_measured="; ".join(reasons),
            qe_somoclu=None,
            max_abs_diff=None,
            qe_ratio=None,
            same_quality=None,
        )
    out["speedup"] = out["somoclu_s"] / out["ours_s"]
    out["met"] = bool(out["speedup"] >= TARGET_BATCH_SPEEDUP and out["same_quality"] is not False)
    return out


# -- entry points --------------------------------------------------------------------------------
def run_som_bench(
    quick: bool = False,
    peer: bool = True,
    *,
    cpu: int | None = 0,
    n_samples: int | None = None,
    online_epochs: int | None = None,
    batch_epochs: int | None = None,
    repeats: int | None = None,
    mrf_samples: int | None = None,
    mrf_epochs: int | None = None,
    somoclu_python: str | os.PathLike | None = None,
) -> dict:
    """Online (vs minisom), batch (vs somoclu) and MRF-SOM (vs our reference loop) training
    figures; a JSON-ready dict.

    ``quick``: 1000 samples, 10 online / 20 batch epochs, MRF-SOM 5000 x 2, one run (~10 s).
    The keyword arguments override single sizes (tests use tiny ones). ``peer=False`` skips
    minisom and somoclu and reports their recorded figures (the MRF-SOM reference loop is ours
    and always runs). ``cpu``: the core to pin to (None: do not pin).
    """
    sizes = dict(QUICK if quick else FULL)
    for key, value in (("n_samples", n_samples), ("online_epochs", online_epochs),
                       ("batch_epochs", batch_epochs), ("repeats", repeats),
                       ("mrf_samples", mrf_samples), ("mrf_epochs", mrf_epochs)):  # fmt: skip
        if value is not None:
            if int(value) < 1:
                raise ValueError(f"{key} must be >= 1, got {value}")
            sizes[key] = int(value)
    started = time.perf_counter()
    problem = make_problem(sizes["n_samples"])
    with pinned_to_cpu(cpu) as pin, _blas_one_thread():
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        online = _bench_online(problem, sizes["online_epochs"], sizes["repeats"], peer)
        batch = _bench_batch(problem, sizes["batch_epochs"], sizes["repeats"], peer,
                             pin["pinned_cpu"], somoclu_python)  # fmt: skip
        mrf = _bench_mrf(sizes["mrf_samples"], sizes["mrf_epochs"], sizes["repeats"])
    return {
        "online": online,
        "batch": batch,
        "mrf": mrf,
        "met": bool(online["met"] and batch["met"] and mrf["met"]),
        "sizes": {**sizes, "grid": list(GRID), "n_features": N_FEATURES, "quick": bool(quick)},
        "machine": {
            **machine_info(),
            **pin,
            "one_core": pin["pinned_cpu"] is not None,
            "blas_threads": 1,
            "load_average_at_start": list(load) if load else None,
            "numba": _version("numba"),
            "minisom": _version("minisom"),
            "somoclu": batch.get("somoclu", {}).get("versions", {}).get("somoclu"),
        },
        "bench_wall_s": time.perf_counter() - started,
    }


def _fmt_s(seconds: float) -> str:
    return f"{seconds:.3f} s" if seconds < 100 else f"{seconds:.0f} s"


def format_som_bench(result: dict) -> str:
    """A small table: figure, ours, peer, ratio, target, PASS/MISS; then quality and machine."""
    o, b, sizes = result["online"], result["batch"], result["sizes"]
    shape = f"{sizes['n_samples']} x {sizes['n_features']}, {sizes['grid'][0]} x {sizes['grid'][1]}"
    rows = [
        (
            f"online ({shape}, {o['epochs']} ep, {o['updates']:,} updates)",
            _fmt_s(o["ours_s"]),
            "minisom " + _fmt_s(o["minisom_s"]) + ("" if o["minisom_measured"] else " *"),
            f"{o['speedup']:.1f} x",
            f">= {o['target_speedup']:g} x",
            "PASS" if o["met"] else "MISS",
        ),
        (
            f"batch ({shape}, {b['epochs']} ep)",
            _fmt_s(b["ours_s"]),
            "somoclu " + _fmt_s(b["somoclu_s"]) + ("" if b["somoclu_measured"] else " *"),
            f"{b['speedup']:.1f} x",
            f">= {b['target_speedup']:g} x",
            "PASS" if b["met"] else "MISS",
        ),
    ]
    r = result.get("mrf")
    if r is not None:
        rows.append(
            (
                f"mrf ({r['n_features']} in, {r['grid'][0]} x {r['grid'][1]} {r['topology'][:3]}, "
                f"{r['epochs']} ep, {r['updates']:,} updates)",
                _fmt_s(r["ours_s"]),
                f"reference loop {_fmt_s(r['reference_full_s'])} **",
                f"{r['speedup']:.1f} x",
                f"<= {r['target_s']:g} s",
                "PASS" if r["met"] else "MISS",
            )
        )
    head = ("SOM training", "ours", "peer", "ratio", "target", "")
    widths = [max(len(r[i]) for r in (head, *rows)) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(head, widths)).rstrip()]
    lines.append("-" * len(lines[0]))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.append("")
    if o["minisom_measured"]:
        verdict = "same result" if o["same_result"] else "DIFFERENT result"
        lines.append(
            f"online: {verdict}, max |w_ours - w_minisom| = {o['max_abs_diff']:.2e} "
            f"(tolerance {SAME_RESULT_TOL:g}); {o['ours_us_per_update']:.2f} vs "
            f"{o['minisom_us_per_update']:.1f} us per update (numba: {o['numba']})"
        )
    else:
        lines.append(f"online: * minisom {o['minisom_source']} ({o['why_not_measured']})")
    if b["somoclu_measured"]:
        lines.append(
            f"batch: {'same quality' if b['same_quality'] else 'DIFFERENT quality'}, "
            f"QE ours {b['qe_ours']:.5f}, somoclu {b['qe_somoclu']:.5f} (initial "
            f"{b['qe_initial']:.5f}); max |w_ours - w_somoclu| = {b['max_abs_diff']:.2e}; "
            f"radius {b['radius'][0]:g} -> {b['radius'][1]:.3f}, somoclu "
            f"{b['somoclu']['versions']['somoclu']} on OMP_NUM_THREADS="
            f"{b['somoclu']['omp_num_threads']}"
        )
    else:
        lines.append(
            f"batch: QE ours {b['qe_ours']:.5f} (initial {b['qe_initial']:.5f}); * somoclu "
            f"{b['somoclu_source']} ({b['why_not_measured']})"
        )
    if r is not None:
        verdict = "same result" if r["same_result"] else "DIFFERENT result"
        lines.append(
            f"mrf: {verdict} (weights and winners bit for bit) on a {r['reference_epochs']}-"
            f"epoch fit of the same data: reference loop {_fmt_s(r['reference_s'])}, ours "
            f"{_fmt_s(r['ours_same_s'])} ({r['reference_us_per_update']:.1f} vs "
            f"{r['ours_same_us_per_update']:.2f} us per update);"
        )
        lines.append(
            f"     ** reference per update x {r['updates']:,} updates; ours on the whole "
            f"workload {r['ours_us_per_update']:.2f} us per update (numba: {r['numba']}); CPU "
            f"seconds of this process: ours {_fmt_s(r['ours_cpu_s'])}, ratio "
            f"{r['speedup_cpu']:.1f} x"
        )
    m = result["machine"]
    pin = f"pinned to CPU {m['pinned_cpu']}" if m.get("one_core") else "NOT pinned"
    note = f" ({m['note']})" if m.get("note") else ""
    machine = (
        f"{m.get('cpu_model', '?')}, {pin}{note}, BLAS on 1 thread; Python "
        f"{m.get('python', '?')}, numpy {m.get('numpy', '?')}; best of {sizes['repeats']}"
    )
    load = m.get("load_average_at_start")
    if load:
        machine += f"; load average {load[0]:.2f}"
    lines += ["", machine]
    return "\n".join(lines)
