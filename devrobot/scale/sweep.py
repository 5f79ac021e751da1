"""`devrobot sweep`: grid and random search over the parameters of any self-touch stage, scored
on the validation split only.

A sweep file (TOML, e.g. `experiments/bal_sweep.toml`)::

    kind = "sweep"
    name = "bal-sweep"
    base = "selftouch.toml"     # SelfTouchConfig file, relative to this one ("": the defaults)
    search = "grid"             # "grid": every combination of [grid]; "random": [random] draws
    points = 8                  # random search: how many points are drawn
    seed = 1                    # the data's and every model's seed; the random draws' seed
    metric = "bal.mean.acc_val" # a validation key (`validation_metrics`)
    goal = "max"                # or "min" (e.g. a quantization error)
    dataset = ""                # a dataset folder to train on; "": babble base.session once
    filter = false              # also train the touch filter (Keras; slow)
    [overrides]                 # dotted SelfTouchConfig keys applied to the base first
    "session.samples" = 2000
    [grid]                      # dotted key -> the values it takes
    "bal.hidden" = [100, 300, 700]
    [random]                    # key -> [choices] | {uniform|log_uniform|int_uniform = [a, b]}
    "bal.learning_rate" = { log_uniform = [0.005, 0.1] }

Every point is a `devrobot.scale` task (`<out>/points/point-<hash>`: its parameters hash, so a
grid that grows keeps its finished points), trained on the train split with the same seed,
scored by `validation_metrics` (the validation split only: the test split is never read). A
sweep over `session.*` keys babbles and builds a dataset in each point; otherwise one `data`
task (`<out>/data`) does it once for all points. Outputs: `<out>/sweep.parquet` (one row per
point: parameters, score, status, every validation number), `<out>/sweep.png` (score per point,
best highlighted), `<out>/best.json` (the best point and its full config).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.config import ConfigError, SelfTouchConfig, from_dict, read_toml, to_dict
from devrobot.io.atomic import atomic_write_json
from devrobot.scale.runner import RunResult, run_tasks
from devrobot.scale.tasks import Task

__all__ = ["Sweep", "SweepResult", "load_sweep", "run_sweep", "sweep_points", "validation_metrics"]

KEYS = ("kind", "name", "base", "search", "points", "seed", "metric", "goal", "dataset",
        "filter", "overrides", "grid", "random")  # fmt: skip
DISTRIBUTIONS = ("uniform", "log_uniform", "int_uniform")
DATA_TASK = "data"


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file (module docstring); `base` has the overrides applied."""

    name: str
    base: SelfTouchConfig
    search: str = "grid"
    grid: dict[str, list] = field(default_factory=dict)
    random: dict[str, Any] = field(default_factory=dict)
    points: int = 8
    seed: int = 1
    metric: str = "bal.mean.acc_val"
    goal: str = "max"
    dataset: str = ""
    filter: bool = False
    source: str = "sweep"

    @property
    def params(self) -> list[str]:
        return list(self.grid if self.search == "grid" else self.random)


def _set(config: SelfTouchConfig, values: dict[str, Any], where: str) -> SelfTouchConfig:
    """`config` with dotted keys set, through the typed loader (errors name `where` and key)."""
    data = to_dict(config)
    for key, value in values.items():
        node = data
        *heads, last = key.split(".")
        for head in heads:
            if not isinstance(node.get(head), dict):
                raise ConfigError(f"{where}: {key!r} is not a SelfTouchConfig key ({head!r} is "
                                  "not a table of it)")  # fmt: skip
            node = node[head]
        if last not in node:
            raise ConfigError(f"{where}: {key!r} is not a SelfTouchConfig key; expected one of "
                              f"{sorted(node)} after {'.'.join(heads) or 'the top'}")  # fmt: skip
        node[last] = value
    return from_dict(SelfTouchConfig, data, where)


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file; errors name the file, the table and the key."""
    path = Path(path)
    raw = read_toml(path, "sweep")
    unknown = sorted(set(raw) - set(KEYS))
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; expected some of {sorted(KEYS)}")
    if raw.get("kind", "sweep") != "sweep":
        raise ConfigError(f'{path}: kind must be "sweep", got {raw["kind"]!r}')
    base = SelfTouchConfig()
    if raw.get("base"):
        base_path = path.parent / raw["base"]
        base = from_dict(SelfTouchConfig, read_toml(base_path), str(base_path))
    base = _set(base, dict(raw.get("overrides", {})), f"{path}, table [overrides]")
    search = raw.get("search", "grid")
    if search not in ("grid", "random"):
        raise ConfigError(f'{path}, key search: expected "grid" or "random", got {search!r}')
    table = raw.get(search, {})
    if not isinstance(table, dict) or not table:
        raise ConfigError(f"{path}: search = {search!r} needs a [{search}] table of dotted "
                          "SelfTouchConfig keys (e.g. \"bal.hidden\" = [100, 300])")  # fmt: skip
    for key, spec in table.items():
        where = f"{path}, table [{search}], key {key!r}"
        if search == "grid" or isinstance(spec, list):
            if not isinstance(spec, list) or not spec:
                raise ConfigError(f"{where}: expected a non-empty list of values")
            for value in spec:
                _set(base, {key: value}, where)
        else:
            kinds = list(spec) if isinstance(spec, dict) else []
            if len(kinds) != 1 or kinds[0] not in DISTRIBUTIONS:
                raise ConfigError(f"{where}: expected a list of choices or one of "
                                  f"{{{' | '.join(DISTRIBUTIONS)} = [low, high]}}")  # fmt: skip
            kind, bounds = next(iter(spec.items()))
            if (not isinstance(bounds, list) or len(bounds) != 2 or bounds[0] > bounds[1]
                    or (kind == "log_uniform" and bounds[0] <= 0)):  # fmt: skip
                raise ConfigError(
                    f"{where}: {kind} needs [low, high] with low <= high"
                    + (" and low > 0" if kind == "log_uniform" else "")
                )
            _set(base, {key: bounds[0]}, where)
    metric = raw.get("metric", "bal.mean.acc_val")
    if "val" not in metric.split(".")[-1].split("_") and ".val." not in metric:
        raise ConfigError(f"{path}, key metric: {metric!r} is not a validation number; a sweep "
                          "is scored on the validation split only (e.g. "
                          "complete.val.success_strict, bal.left_hand.acc_val)")  # fmt: skip
    goal = raw.get("goal", "max")
    if goal not in ("max", "min"):
        raise ConfigError(f'{path}, key goal: expected "max" or "min", got {goal!r}')
    points, seed = raw.get("points", 8), raw.get("seed", 1)
    if not isinstance(points, int) or points < 1 or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"{path}: points must be >= 1 and seed >= 0 (integers)")
    return Sweep(
        name=raw.get("name", path.stem), base=base, search=search,
        grid=dict(table) if search == "grid" else {},
        random=dict(table) if search == "random" else {}, points=points, seed=seed,
        metric=metric, goal=goal, dataset=raw.get("dataset", ""),
        filter=bool(raw.get("filter", False)), source=str(path),
    )  # fmt: skip


def sweep_points(sweep: Sweep) -> list[dict[str, Any]]:
    """The parameter values of every point: the grid's combinations (in the file's key order,
    the last key varying fastest), or `points` random draws from the sweep seed's stream."""
    if sweep.search == "grid":
        keys = list(sweep.grid)
        return [dict(zip(keys, combo)) for combo in itertools.product(*sweep.grid.values())]
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([sweep.seed, 0x5EE9])))
    out = []
    for _ in range(sweep.points):
        point = {}
        for key, spec in sweep.random.items():
            if isinstance(spec, list):
                point[key] = spec[int(rng.integers(len(spec)))]
                continue
            kind, (low, high) = next(iter(spec.items()))
            if kind == "uniform":
                point[key] = float(rng.uniform(low, high))
            elif kind == "log_uniform":  # log x ~ U(log low, log high)
                point[key] = float(math.exp(rng.uniform(math.log(low), math.log(high))))
            else:
                point[key] = int(rng.integers(int(low), int(high) + 1))
        out.append(point)
    return out


def point_id(values: dict[str, Any]) -> str:
    text = json.dumps(values, sort_keys=True)
    return f"point-{hashlib.sha256(text.encode()).hexdigest()[:10]}"


# --- the tasks ----------------------------------------------------------------------------------
def _make_data(out: Path, seed: int, config: SelfTouchConfig, progress) -> Path:
    """Babble `config.session` (seeded) into `out/babble`, build `out/dataset` (resumable)."""
    from devrobot.config import replace
    from devrobot.pipeline.experiment import _babble, _dataset

    for line in (_babble(replace(config.session, seed=seed), out / "babble"),
                 _dataset(out / "babble", out / "dataset")):  # fmt: skip
        if line:
            progress(line)
    return out / "dataset"


def data_task(out: Path, seed: int, config: SelfTouchConfig, progress) -> dict:
    """The sweep's shared dataset (one babbling session)."""
    from devrobot.io.dataset_files import read_dataset

    path = _make_data(out, seed, config, progress)
    return {"samples": int(read_dataset(path).card["samples"])}


def validation_metrics(models, data, config: SelfTouchConfig) -> dict[str, Any]:
    """The numbers of trained models on the validation split only (flat keys, `None` where
    there is nothing to score): `som.<chain>.qe_val`, `bal.<part>.acc_val`, `filter.acc_val`,
    `bal.mean.acc_val`, `complete.val.*` (with the filter), `data.val_rows`. Nothing here reads
    a test row."""
    from devrobot.pipeline.selftouch import (
        CHAINS,
        MRF_REGIONS,
        _complete_metrics,
        bal_accuracy,
        evaluate_complete,
        filter_accuracy,
        som_rows,
    )

    metrics: dict[str, Any] = {}
    for chain, som in models.soms.items():
        x = data.joints[np.ix_(som_rows(data, "val", config.som), list(CHAINS[chain]))]
        metrics[f"som.{chain}.qe_val"] = som.quantization_error(x) if len(x) else None
    if len(models.soms) == len(CHAINS) and len(models.mrfsoms) == len(MRF_REGIONS):
        accuracies = []
        for part in models.bals:
            acc = bal_accuracy(models, data, part, "val", config.bal.readout)
            metrics[f"bal.{part}.acc_val"] = acc
            if acc is not None and math.isfinite(acc):
                accuracies.append(acc)
        # the associators' mean over the parts they were trained for
        metrics["bal.mean.acc_val"] = float(np.mean(accuracies)) if accuracies else None
    if models.filter is not None:
        metrics["filter.acc_val"] = filter_accuracy(models, data, "val")
    rows = data.rows("val")
    if len(rows) and not models.missing():  # the complete model needs the filter too
        result = evaluate_complete(models, data.joints[rows],
                                   {p: c[rows] for p, c in data.chips.items()},
                                   config.bal.readout)  # fmt: skip
        metrics.update(_complete_metrics("complete.val", result, counts=False))
    metrics["data.val_rows"] = int(len(rows))
    metrics["data.val_touch_rows"] = int(len(data.rows("val", touch_only=True)))
    return {k: None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in metrics.items()}  # fmt: skip


def point_task(out: Path, seed: int, config: SelfTouchConfig, dataset: str, filter: bool,
               metric: str, progress) -> dict:  # fmt: skip
    """One sweep point: train on the train split, score the validation split; `dataset` ""
    babbles and builds one in `out` first (a sweep over session parameters)."""
    from devrobot.io.dataset_files import read_dataset
    from devrobot.pipeline.selftouch import touch_data, train_models

    path = Path(dataset) if dataset else _make_data(out, seed, config, progress)
    data = touch_data(read_dataset(path), config.samples)
    models = train_models(data, seed, config.som, config.mrfsom, config.bal,
                          config.filter if filter else None)  # fmt: skip
    metrics = validation_metrics(models, data, config)
    atomic_write_json(out / "metrics.json", metrics)
    return {"score": metrics.get(metric), "metrics": metrics, "samples": int(len(data.split))}


# --- the run ------------------------------------------------------------------------------------
@dataclass
class SweepResult:
    """What `run_sweep` wrote: the table (pandas), the best row, the task run."""

    out: Path
    table: Any
    best: dict | None
    run: RunResult
    sweep: Sweep

    def line(self) -> str:
        n = len(self.table)
        if self.best is None:
            head = f"no point scored {self.sweep.metric}"
        else:
            params = ", ".join(f"{k}={_short(v)}" for k, v in self.best["params"].items())
            head = (f"best {self.sweep.metric} {self.best['score']:.4g} at {params} "
                    f"({self.best['point']})")  # fmt: skip
        failed = len(self.run.failed)
        return (f"sweep {self.sweep.name}: {n} point{'s' * (n != 1)} ({self.sweep.search} over "
                f"{', '.join(self.sweep.params)}{f'; {failed} failed' if failed else ''}), "
                f"{head} -> {self.out / 'sweep.parquet'}, {self.out / 'sweep.png'}")  # fmt: skip


def _short(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def run_sweep(sweep: Sweep, out: str | Path, executor, *, retries: int = 2,
              progress=None) -> SweepResult:  # fmt: skip
    """Run every point of `sweep` (module docstring) on `executor` into `out`."""
    import pandas as pd

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda line: None)
    dataset = sweep.dataset
    per_point_data = any(k.startswith("session.") for k in sweep.params)
    if not dataset and not per_point_data:
        task = Task(DATA_TASK, "devrobot.scale.sweep:data_task", {"config": sweep.base},
                    sweep.seed)  # fmt: skip
        data = run_tasks([task], executor, out, retries=retries, progress=say,
                         name=f"sweep {sweep.name}: data")  # fmt: skip
        data.raise_failures()
        dataset = str((out / DATA_TASK / "dataset").resolve())
    elif dataset:
        dataset = str(Path(dataset).resolve())
    points = sweep_points(sweep)
    tasks, configs = [], {}
    for k, values in enumerate(points):
        config = _set(sweep.base, values, f"{sweep.source}: point {k}")
        tid = point_id(values)
        if tid in configs:
            continue  # a random draw repeated: scored once
        configs[tid] = config
        tasks.append(Task(tid, "devrobot.scale.sweep:point_task",
                          {"config": config, "dataset": "" if per_point_data else dataset,
                           "filter": sweep.filter, "metric": sweep.metric},
                          sweep.seed, params={"point": k, **values}))  # fmt: skip
    run = run_tasks(tasks, executor, out / "points", retries=retries, progress=say,
                    name=f"sweep {sweep.name}")  # fmt: skip
    rows = []
    for task, record in zip(tasks, run.records):
        result = run.results.get(task.id) or {}
        metrics = result.get("metrics", {})
        rows.append({"point": task.id, **{k: task.params[k] for k in sweep.params},
                     "score": result.get("score"), "status": record["status"],
                     "seconds": record.get("duration_s"),
                     **{f"val:{k}": v for k, v in sorted(metrics.items())}})  # fmt: skip
    table = pd.DataFrame(rows)
    table["score"] = pd.to_numeric(table["score"], errors="coerce")
    scored = table.dropna(subset=["score"])
    best = None
    if len(scored):
        k = scored["score"].idxmax() if sweep.goal == "max" else scored["score"].idxmin()
        row = table.loc[k]
        best = {"point": row["point"], "score": float(row["score"]), "metric": sweep.metric,
                "goal": sweep.goal, "params": {p: _plain(row[p]) for p in sweep.params},
                "config": to_dict(configs[row["point"]])}  # fmt: skip
    table["best"] = table["point"] == (best["point"] if best else None)
    _write_table(table, out / "sweep.parquet")
    atomic_write_json(out / "best.json", best)
    _plot(table, sweep, out / "sweep.png")
    return SweepResult(out, table, best, run, sweep)


def _plain(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def _write_table(table, path: Path) -> None:
    """Parquet, atomically (list-valued parameters, e.g. grids, as JSON text)."""
    import io

    from devrobot.io.atomic import atomic_write_bytes

    frame = table.copy()
    for column in frame.columns:
        if frame[column].map(lambda v: isinstance(v, (list, tuple, dict))).any():
            frame[column] = frame[column].map(json.dumps)
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    atomic_write_bytes(path, buffer.getvalue())


def _plot(table, sweep: Sweep, path: Path) -> None:
    """Score per point; with one numeric parameter, score against it; best in red."""
    from devrobot.viz import new_figure, save_figure

    fig = new_figure(figsize=(7.0, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    scores = table["score"].to_numpy(dtype=float)
    params = sweep.params
    numeric = len(params) == 1 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                       for v in table[params[0]])  # fmt: skip
    x = table[params[0]].to_numpy(dtype=float) if numeric else np.arange(len(table))
    ax.plot(x, scores, "o", color="tab:blue", label="point")
    if table["best"].any():
        k = int(np.flatnonzero(table["best"].to_numpy())[0])
        ax.plot([x[k]], [scores[k]], "*", color="tab:red", markersize=16, label="best")
        label = ", ".join(f"{p}={_short(table[p].iloc[k])}" for p in params)
        ax.annotate(label, (x[k], scores[k]), textcoords="offset points", xytext=(6, 6),
                    fontsize=8, color="tab:red")  # fmt: skip
    if numeric:
        ax.set_xlabel(params[0])
        spec = sweep.random.get(params[0]) if sweep.search == "random" else None
        if isinstance(spec, dict) and "log_uniform" in spec:
            ax.set_xscale("log")
    else:
        ax.set_xlabel("point (" + ", ".join(params) + ")")
        ax.set_xticks(x)
        ax.set_xticklabels(["/".join(_short(table[p].iloc[i]) for p in params)
                            for i in range(len(table))], rotation=60, fontsize=7)  # fmt: skip
    ax.set_ylabel(f"{sweep.metric} (validation split)")
    ax.set_title(f"sweep {sweep.name}: {sweep.search} search, {len(table)} points")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
