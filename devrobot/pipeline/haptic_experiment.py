"""Haptic object recognition with the T-MPSOM chain (seed 000): `devrobot train tmpsom` and the
experiment `devrobot experiment run experiments/haptic_tmpsom.toml` (kind "haptic_tmpsom").

The experiment records `explorations` explorations of each object with `record_seed` (the
paper's 30: its training and its test set) and `heldout_explorations` of each with
`heldout_seed` (other object poses and noise, never trained on), through
`devrobot.pipeline.haptic.explore` / `build_haptic_dataset`; then, for each variant and model
seed, trains the chain exactly as the paper (5000 grasps, STM, SOM on 1000 samples), tests it
on the 30 (the paper's protocol) and on the held-out explorations (beyond the paper). The
additive variant is also trained with every map side scaled by `sweep_scales` (the paper's
open question: does it discriminate the objects with more neurons?).

Scores of one trained model (`evaluate`), on the SOM winners' map coordinates:

- `shapes_separated` (of 3) / `objects_separated` (of 6): labels whose explorations are all
  leave-one-out placed -- every other exploration nearest on the map (all of them on a tie)
  has the same label (`devrobot.models.haptic_chain.separated`): the label has a region of
  its own, no other label's winner is closer to any of its explorations than its own;
- `separation_score`: the silhouette of the winners grouped by object (-1..1;
  `shape_separation_score` by shape);
- `heldout_accuracy`: held-out explorations classified by the nearest object region (the
  object of the training winner nearest to its winner), `heldout_shape_accuracy` the shape.

Layout::

    <out>/config.json  <out>/record/{train,heldout}/  <out>/datasets/{train,heldout}/
    <out>/models/<variant>[-x<scale>]-seed<k>/  (model directory + metrics.json)
    <out>/results.json  <out>/report.md  <out>/figures/

A killed run resumes: a model directory with `metrics.json` is done, a dataset that exists is
reused (the recording itself resumes per `explore`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from devrobot.config import HapticExperimentConfig, TMPSOMChainSettings
from devrobot.io.atomic import atomic_write_json, atomic_write_text
from devrobot.models.haptic_chain import (
    Explorations,
    HapticChain,
    explorations_from_frame,
    loo_placed,
    scaled_settings,
    separated,
    separation_score,
)
from devrobot.models.tmpsom import normalize
from devrobot.pipeline.experiment import (
    aggregate,
    claim_experiment_dir,
    pin_threads,
    print_progress,
    software_versions,
)
from devrobot.scale.mapping import map_calls

__all__ = [
    "PAPER",
    "RESULT_KEYS",
    "evaluate",
    "read_haptic",
    "run_haptic_experiment",
    "summary_line",
    "train_stage",
]

RESULT_KEYS = (
    "<variant>.shapes_separated", "<variant>.objects_separated", "<variant>.separation_score",
    "<variant>.shape_separation_score", "<variant>.loo_accuracy",
    "<variant>.heldout_accuracy", "<variant>.heldout_shape_accuracy",
    "<variant>.ms_per_iteration", "sweep.additive.x<scale>.<score>",
)  # fmt: skip
"""The stable keys of `results.json["metrics"]` (each {"mean", "std", "values"} over seeds)."""

PAPER = {  # seed 000 section 7, its 30 training explorations tested (Fig. 5)
    "multiplicative": {"shapes_separated": "3", "objects_separated": "4-5",
                       "note": "shapes separated; objects apart except one boccia taken for "
                       "a boule"},
    "additive": {"shapes_separated": "2", "objects_separated": "~0",
                 "note": "shapes separated except the boccia confused with the cylinder; "
                 "objects within a shape not told apart"},
}  # fmt: skip
"""What the paper reports, read in this experiment's scores: one boccia in the boule region
breaks the boccia's region and possibly the boule's (4-5 of 6); a boccia among the cylinders
breaks the spheres' region (2 of 3 shapes)."""

Progress = Callable[[str], None]


# --- data ---------------------------------------------------------------------------------------
def _read_frame(path):
    """The rows of a haptic dataset directory (`devrobot dataset build --kind haptic`)."""
    from devrobot.io.dataset_files import read_dataset

    dataset = read_dataset(path)
    if dataset.kind != "haptic":
        raise ValueError(f"{path}: a {dataset.kind} dataset, expected a haptic one")
    return dataset.frame


def read_haptic(path) -> Explorations:
    """A haptic dataset directory as explorations."""
    return explorations_from_frame(_read_frame(path), str(Path(path) / "data.parquet"))


def split_rows(path, split: str) -> tuple[Explorations, Explorations | None]:
    """(training explorations, held-out ones or None): `split` "all" trains on every
    exploration (the paper), "train" on the rows of split "train" and holds out the rest."""
    frame = _read_frame(path)
    where = str(Path(path) / "data.parquet")
    if split == "all":
        return explorations_from_frame(frame, where), None
    if split != "train":
        raise ValueError(f"split must be 'all' or 'train', got {split!r}")
    rest = frame[frame["split"] != "train"]
    if len(rest) == 0:
        raise ValueError(f"{where}: every row is in split 'train'; nothing to hold out")
    return (explorations_from_frame(frame[frame["split"] == "train"], f"{where} (split train)"),
            explorations_from_frame(rest, f"{where} (splits other than train)"))  # fmt: skip


# --- one model ----------------------------------------------------------------------------------
def _sums(values: np.ndarray, data: Explorations) -> np.ndarray:
    out = np.zeros((len(data), values.shape[1]))
    np.add.at(out, data.index, values)
    return out


def _loo_nearest(X: np.ndarray, labels: np.ndarray) -> float:
    """Leave-one-out 1-NN accuracy (Euclidean) of the rows of X."""
    d = np.sqrt(np.sum((X[:, None] - X[None]) ** 2, axis=-1))
    np.fill_diagonal(d, np.inf)
    return float(np.mean(labels[d.argmin(axis=1)] == labels))


def raw_features(data: Explorations) -> np.ndarray:
    """(E, 2 x (joints + sensors)): each exploration's mean and std over its grasps of every
    joint angle (deg) and pressure (counts): the baseline's features."""
    values = np.hstack([data.joints, data.pressure])
    counts = np.bincount(data.index, minlength=len(data))[:, None]
    mean = _sums(values, data) / counts
    std = np.sqrt(np.maximum(_sums(values**2, data) / counts - mean**2, 0.0))
    return np.hstack([mean, std])


def stage_scores(chain: HapticChain, data: Explorations) -> dict[str, float]:
    """Where the object information goes: leave-one-out 1-NN accuracy (by object) of the
    exploration sums of each stage's per-grasp vector, each sum scaled to unit length (the
    STM = `map3`; `map2_pooled`: map2's output through map3's row arbor, the part of it
    map3 can see), and of the SOM winners' map coordinates (`som`)."""
    _, _, hand, pressure = chain.code.encode(data, chain.settings)
    outputs = chain.map_outputs(data)
    x1, x2 = (x.reshape(x.shape[0], -1) for x in outputs[:2])
    # map2's output as map3's arbor sees it: sum_m A(i, m) a_m over map3's rows (eq. 3)
    pooled = normalize(chain._as_input(outputs[1])) @ chain.maps[2]._arbor_a.T
    x3 = chain.grasp_activity(data)  # what the STM sums (after the softmax, if any)
    out = {name: _loo_nearest(normalize(_sums(v, data)), data.objects)
           for name, v in (("hand_code", hand), ("pressure", pressure), ("map1", x1),
                           ("map2", x2), ("map2_pooled", pooled),
                           ("map3", x3))}  # fmt: skip
    out["som"] = float(np.mean(loo_placed(chain.winners(data), data.objects)))
    return out


def baseline(train: Explorations, heldout: Explorations | None) -> dict[str, float]:
    """1-NN on `raw_features` standardized with the training explorations' mean / std: its
    leave-one-out accuracy on the training explorations and its held-out accuracy."""
    features = raw_features(train)
    mean, std = features.mean(axis=0), features.std(axis=0) + 1e-9
    z = (features - mean) / std
    out = {"baseline_loo_accuracy": _loo_nearest(z, train.objects)}
    if heldout is not None and len(heldout):
        zh = (raw_features(heldout) - mean) / std
        d = np.sqrt(np.sum((zh[:, None] - z[None]) ** 2, axis=-1))
        out["baseline_heldout_accuracy"] = float(np.mean(train.objects[d.argmin(1)]
                                                         == heldout.objects))  # fmt: skip
    return out


def evaluate(chain: HapticChain, train: Explorations, heldout: Explorations | None) -> dict:
    """The scores of one trained chain (module doc), plus the winners for the figures."""
    positions = chain.winners(train)
    n_shapes, shapes = separated(positions, train.shapes)
    n_objects, objects = separated(positions, train.objects)
    metrics = {
        "shapes_separated": n_shapes,
        "objects_separated": n_objects,
        "separation_score": separation_score(positions, train.objects),
        "shape_separation_score": separation_score(positions, train.shapes),
        "loo_accuracy": float(np.mean(loo_placed(positions, train.objects))),
        "ms_per_iteration": 1e3 * chain.train_seconds.get("per_iteration", float("nan")),
        **{f"stage_loo.{k}": v for k, v in stage_scores(chain, train).items()},
        **baseline(train, heldout),
        "separated_shapes": shapes,
        "separated_objects": objects,
        "neurons": list(chain.n_neurons),
        "winners": positions.tolist(),
        "objects": train.objects.tolist(),
        "shapes": train.shapes.tolist(),
    }
    if heldout is not None and len(heldout):
        predicted = chain.classify(heldout)
        shape_of = dict(zip(train.objects.tolist(), train.shapes.tolist()))
        metrics["heldout_accuracy"] = float(np.mean(predicted == heldout.objects))
        metrics["heldout_shape_accuracy"] = float(np.mean(
            [shape_of[p] == s for p, s in zip(predicted, heldout.shapes)]))  # fmt: skip
        metrics["heldout_winners"] = chain.winners(heldout).tolist()
        metrics["heldout_objects"] = heldout.objects.tolist()
        metrics["heldout_shapes"] = heldout.shapes.tolist()
        metrics["heldout_predicted"] = [str(p) for p in predicted]
    return metrics


def _dataset_of(path: Path, out: Path) -> Path:
    """`path` if it is a dataset directory; a folder of haptic recordings (`devrobot haptic
    explore --out`) becomes its dataset in `<out>/dataset` first (reused when there)."""
    from devrobot.io.dataset_files import SCHEMA_FILE

    if (path / SCHEMA_FILE).is_file() or not path.is_dir():
        return path  # read_dataset says what is wrong with it
    from devrobot.pipeline.haptic import build_haptic_dataset, find_haptic_runs

    target = out / "dataset"
    if not target.exists():
        build_haptic_dataset(find_haptic_runs(path), target, seed=0)
    return target


def train_stage(
    dataset,
    out,
    *,
    variant: str = "multiplicative",
    seed: int = 1,
    settings: TMPSOMChainSettings | None = None,
    split: str = "all",
    progress=None,
) -> str:
    """`devrobot train tmpsom`: train the chain on a haptic dataset, write the model directory
    with its Fig. 5 panel and metrics.json; returns the one-line summary."""
    from devrobot.viz.haptic_plots import write_centres_figure

    settings = replace(settings or TMPSOMChainSettings(), variant=variant)
    dataset = _dataset_of(Path(dataset), Path(out))
    train, heldout = split_rows(dataset, split)
    if len(set(train.objects.tolist())) < 2:
        raise ValueError(f"{dataset}: needs explorations of >= 2 objects, got {len(train)}")
    chain = HapticChain(settings, seed).fit(train, progress=progress)
    out = chain.save(out)
    metrics = evaluate(chain, train, heldout)
    atomic_write_json(out / "metrics.json", metrics)
    figure = write_centres_figure(out / "fig5.png", [{
        "positions": np.asarray(metrics["winners"]), "objects": metrics["objects"],
        "shapes": metrics["shapes"],
        "title": f"{variant}: {len(train)} training explorations (seed {seed})"}],
        tuple(settings.som_grid))  # fmt: skip
    n = chain.n_neurons
    held = (f", held-out {metrics['heldout_accuracy']:.0%}" if "heldout_accuracy" in metrics
            else "")  # fmt: skip
    return (
        f"tmpsom {variant}: {len(train)} explorations ({len(train.index)} grasps), "
        f"{n[0]}/{n[1]}/{n[2]} T-MPSOM + {n[3]} SOM neurons, {settings.iterations} iterations "
        f"at {metrics['ms_per_iteration']:.2f} ms; shapes {metrics['shapes_separated']}/"
        f"{len(set(train.shapes.tolist()))}, objects {metrics['objects_separated']}/"
        f"{len(set(train.objects.tolist()))} separated (silhouette "
        f"{metrics['separation_score']:.2f}){held} -> {out} ({figure.name})"
    )


# --- the experiment -----------------------------------------------------------------------------
def _record(config: HapticExperimentConfig, out: Path, progress: Progress) -> tuple[Path, Path]:
    """The training and held-out datasets (recorded and built unless they exist)."""
    from devrobot.pipeline import haptic

    paths = []
    for name, count, seed in (
        ("train", config.explorations, config.record_seed),
        ("heldout", config.heldout_explorations, config.heldout_seed),
    ):
        dataset = out / "datasets" / name
        paths.append(dataset)
        if dataset.exists() or count == 0:
            continue
        started = time.perf_counter()
        runs = haptic.explore(list(config.objects), count, seed, out / "record" / name,
                              workers=config.workers, progress=False)  # fmt: skip
        haptic.build_haptic_dataset(runs, dataset, seed=0)
        progress(f"{name}: {count} explorations x {len(config.objects)} objects recorded "
                 f"(seed {seed}, {time.perf_counter() - started:.0f} s) -> {dataset}")  # fmt: skip
    return paths[0], paths[1]


def _job_dir(out: Path, variant: str, scale: float, seed: int) -> Path:
    label = variant if scale == 1.0 else f"{variant}-x{scale:g}"
    return out / "models" / f"{label}-seed{seed}"


def _run_job(args: tuple) -> dict:
    settings, seed, train_path, heldout_path, directory = args
    directory = Path(directory)
    done = directory / "metrics.json"
    if done.exists():
        return json.loads(done.read_text())
    pin_threads()
    train = read_haptic(train_path)
    heldout = read_haptic(heldout_path) if Path(heldout_path).exists() else None
    chain = HapticChain(settings, seed).fit(train)
    chain.save(directory)
    metrics = evaluate(chain, train, heldout)
    atomic_write_json(done, metrics)
    return metrics


SCORES = ("shapes_separated", "objects_separated", "separation_score", "shape_separation_score",
          "loo_accuracy", "heldout_accuracy", "heldout_shape_accuracy", "ms_per_iteration",
          "baseline_loo_accuracy", "baseline_heldout_accuracy",
          *(f"stage_loo.{k}" for k in ("hand_code", "pressure", "map1", "map2",
                                       "map2_pooled", "map3", "som")))  # fmt: skip


def run_haptic_experiment(
    config: HapticExperimentConfig,
    out,
    *,
    figures: bool = True,
    datasets: tuple[Path, Path] | None = None,
    progress: Progress = print_progress,
) -> dict:
    """Record (or reuse `datasets` = (train, heldout) dataset directories), train every
    variant x seed and the sweep, aggregate into results.json, write the report."""
    out = Path(out)
    record = claim_experiment_dir(out, config)
    started = time.perf_counter()
    progress(f"experiment {config.name}: {len(config.objects)} objects x {config.explorations} "
             f"explorations (+{config.heldout_explorations} held out), variants "
             f"{', '.join(config.variants)} x {len(config.seeds)} seeds -> {out}")  # fmt: skip
    train_path, heldout_path = datasets if datasets else _record(config, out, progress)
    record_s = time.perf_counter() - started
    jobs: dict[tuple[str, float, int], tuple] = {}
    for variant in config.variants:
        for seed in config.seeds:
            settings = replace(config.chain, variant=variant)
            jobs[(variant, 1.0, seed)] = (settings, seed)
    for scale in config.sweep_scales:
        for seed in config.sweep_seeds:
            settings = scaled_settings(replace(config.chain, variant="additive"), scale)
            jobs.setdefault(("additive", float(scale), seed), (settings, seed))
    keys = list(jobs)
    args = [(*jobs[k], str(train_path), str(heldout_path), str(_job_dir(out, k[0], k[1], k[2])))
            for k in keys]  # fmt: skip
    workers = min(config.workers, len(args))
    progress(f"training {len(args)} models on {workers} worker(s)")
    trained_at = time.perf_counter()
    per_job = map_calls(_run_job, args, workers=workers)
    by_key = dict(zip(keys, per_job))
    models_s = time.perf_counter() - trained_at
    metrics: dict[str, dict] = {}
    for variant in config.variants:
        per_seed = {seed: {k: by_key[(variant, 1.0, seed)].get(k) for k in SCORES}
                    for seed in config.seeds}  # fmt: skip
        for key, value in aggregate(per_seed).items():
            metrics[f"{variant}.{key}"] = value
    sweep = []
    for scale in config.sweep_scales:
        per_seed = {seed: {k: by_key[("additive", float(scale), seed)].get(k) for k in SCORES}
                    for seed in config.sweep_seeds}  # fmt: skip
        for key, value in aggregate(per_seed).items():
            metrics[f"sweep.additive.x{scale:g}.{key}"] = value
        sweep.append({"scale": scale,
                      "neurons": by_key[("additive", float(scale), config.sweep_seeds[0])][
                          "neurons"]})  # fmt: skip
    confusions = {variant: _confusions([by_key[(variant, 1.0, s)] for s in config.seeds])
                  for variant in config.variants}  # fmt: skip
    results = {
        "name": config.name,
        "config": record["config"],
        "metrics": metrics,
        "paper": PAPER,
        "sweep": sweep,
        "confusions": confusions,
        "datasets": {"train": str(train_path), "heldout": str(heldout_path)},
        "split": {
            "kind": "exploration",
            "train": f"record_seed {config.record_seed}",
            "heldout": f"heldout_seed {config.heldout_seed} (other poses, never trained)",
            "paper_protocol": "tested on its 30 training explorations",
        },  # fmt: skip
        "software": software_versions(),
        "record_s": record_s,
        "models_s": models_s,
        "wall_s": time.perf_counter() - started,
    }
    atomic_write_json(out / "results.json", results)
    if figures:
        write_report(config, out, results, by_key)
    return results


def _confusions(runs: list[dict]) -> dict[str, int]:
    """'a|b' -> how many times (over seeds) an exploration of a had a nearest exploration of
    b on the map (leave one out), a != b."""
    counts: dict[str, int] = {}
    for run in runs:
        positions = np.asarray(run["winners"])
        labels = np.asarray(run["objects"])
        d = np.sqrt(((positions[:, None] - positions[None]) ** 2).sum(-1))
        np.fill_diagonal(d, np.inf)
        for e, row in enumerate(d):
            for other in set(labels[row <= row.min() + 1e-9].tolist()) - {labels[e]}:
                key = f"{labels[e]}|{other}"
                counts[key] = counts.get(key, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))


def summary_line(results: dict, out: Path, wall_s: float) -> str:
    """The one line `devrobot experiment run` prints."""
    m = results["metrics"]

    def show(key: str, fmt: str = "{:.1f}") -> str:
        v = m.get(key)
        return "n/a" if not v else fmt.format(v["mean"])

    parts = [
        f"{variant}: shapes {show(f'{variant}.shapes_separated')}/3, objects "
        f"{show(f'{variant}.objects_separated')}/6, silhouette "
        f"{show(f'{variant}.separation_score', '{:.2f}')}, held-out "
        f"{show(f'{variant}.heldout_accuracy', '{:.0%}')}"
        for variant in results["config"]["variants"]
    ]
    return (f"experiment {results['name']}: " + "; ".join(parts)
            + f"; {wall_s:.0f} s -> {out / 'results.json'}")  # fmt: skip


# --- report -------------------------------------------------------------------------------------
def _ms(metric: dict | None, fmt: str = "{:.2f}") -> str:
    if not metric:
        return "n/a"
    return f"{fmt.format(metric['mean'])} ± {fmt.format(metric['std'])}"


def write_report(config: HapticExperimentConfig, out: Path, results: dict, by_key: dict) -> Path:
    """report.md with the table, Fig. 5 A/B, the held-out figure and the sweep figure."""
    from devrobot.viz.haptic_plots import write_centres_figure, write_sweep_figure

    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    grid = tuple(config.chain.som_grid)
    first = config.seeds[0]
    runs = {v: by_key[(v, 1.0, first)] for v in config.variants}
    letters = "ABCDEFGH"
    fig5 = write_centres_figure(figures / "fig5_centres.png", [
        {"positions": np.asarray(r["winners"]), "objects": r["objects"], "shapes": r["shapes"],
         "title": f"{letters[k]}. {v} (seed {first}): objects {r['objects_separated']}/6, "
                  f"shapes {r['shapes_separated']}/3"}
        for k, (v, r) in enumerate(runs.items())], grid,
        "Centres of activity in the SOM, the 30 test (= training) explorations")  # fmt: skip
    held_fig = None
    if all("heldout_winners" in r for r in runs.values()):
        held_fig = write_centres_figure(figures / "heldout_centres.png", [
            {"positions": np.asarray(r["heldout_winners"]), "objects": r["heldout_objects"],
             "shapes": r["heldout_shapes"],
             "title": f"{v} (seed {first}): held-out, {r['heldout_accuracy']:.0%} correct"}
            for v, r in runs.items()], grid,
            "Held-out explorations (other poses and seed) on the same SOMs")  # fmt: skip
    m = results["metrics"]
    scales = [s["scale"] for s in results["sweep"]]
    neurons = [s["neurons"][2] for s in results["sweep"]]
    series = {}
    for score, label in (("objects_separated", "objects separated / 6"),
                         ("shapes_separated", "shapes separated / 3"),
                         ("heldout_accuracy", "held-out accuracy")):  # fmt: skip
        values = [m.get(f"sweep.additive.x{s:g}.{score}") for s in scales]
        if all(values):
            div = {"objects_separated": 6.0, "shapes_separated": 3.0}.get(score, 1.0)
            series[label] = [(v["mean"] / div, v["std"] / div) for v in values]
    sweep_fig = write_sweep_figure(figures / "additive_sweep.png", scales, neurons, series,
                                   "Additive T-MPSOM: map sides scaled")  # fmt: skip
    rows = ["| variant | shapes separated (of 3) | objects separated (of 6) | silhouette, objects "
            "| silhouette, shapes | LOO placed | held-out accuracy | held-out shape | paper "
            "(shapes / objects) | ms / iteration |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for v in config.variants:
        paper = PAPER.get(v, {})
        rows.append(
            f"| {v} | {_ms(m.get(f'{v}.shapes_separated'), '{:.1f}')} | "
            f"{_ms(m.get(f'{v}.objects_separated'), '{:.1f}')} | "
            f"{_ms(m.get(f'{v}.separation_score'))} | {_ms(m.get(f'{v}.shape_separation_score'))} "
            f"| {_ms(m.get(f'{v}.loo_accuracy'))} | {_ms(m.get(f'{v}.heldout_accuracy'))} | "
            f"{_ms(m.get(f'{v}.heldout_shape_accuracy'))} | {paper.get('shapes_separated', '?')} "
            f"/ {paper.get('objects_separated', '?')} | {_ms(m.get(f'{v}.ms_per_iteration'))} |"
        )
    v0 = config.variants[0]
    rows.append(
        f"| baseline: 1-NN on raw joints + pressures | | | | | "
        f"{_ms(m.get(f'{v0}.baseline_loo_accuracy'))} | "
        f"{_ms(m.get(f'{v0}.baseline_heldout_accuracy'))} | | | |"
    )
    stages = ("hand_code", "pressure", "map1", "map2", "map2_pooled", "map3", "som")
    stage_rows = ["| variant | " + " | ".join(stages) + " |",
                  "| --- |" + " --- |" * len(stages)]  # fmt: skip
    for v in config.variants:
        stage_rows.append(f"| {v} | " + " | ".join(
            _ms(m.get(f"{v}.stage_loo.{k}")) for k in stages) + " |")  # fmt: skip
    sweep_rows = [
        "| scale | neurons (map1/map2/map3) | objects separated | shapes separated | "
        "silhouette | held-out accuracy |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for s in results["sweep"]:
        k = f"sweep.additive.x{s['scale']:g}"
        sweep_rows.append(
            f"| x{s['scale']:g} | {'/'.join(map(str, s['neurons'][:3]))} | "
            f"{_ms(m.get(f'{k}.objects_separated'), '{:.1f}')} | "
            f"{_ms(m.get(f'{k}.shapes_separated'), '{:.1f}')} | "
            f"{_ms(m.get(f'{k}.separation_score'))} | {_ms(m.get(f'{k}.heldout_accuracy'))} |"
        )
    confusion_lines = [
        f"- {v}: " + (", ".join(f"{k.replace('|', ' -> ')} x{n}" for k, n in
                                list(c.items())[:6]) or "none")
        for v, c in results["confusions"].items()
    ]  # fmt: skip

    def link(path):
        return f"![{path.stem}]({path.relative_to(out)})" if path else ""

    text = "\n".join([
        f"# Haptic object recognition with T-MPSOMs (seed 000): {config.name}", "",
        f"{len(config.objects)} objects x {config.explorations} explorations recorded with seed "
        f"{config.record_seed} (training set, and the paper's test set), "
        f"{config.heldout_explorations} more of each with seed {config.heldout_seed} (held out: "
        f"other poses, never trained on). Chain {config.chain.map1} -> {config.chain.map2} -> "
        f"{config.chain.map3} T-MPSOMs, arbor sigma {config.chain.arbor_sigma}, "
        f"{config.chain.iterations} training grasps, SOM {grid} on {config.chain.som_samples} "
        f"samples. Every number: mean ± std over model seeds {list(config.seeds)}.", "",
        "Scores: a label is *separated* when every one of its explorations has, as its nearest "
        "other exploration on the SOM (leave one out, all of them on a tie), one of the same "
        "label; *silhouette* of the winners' map coordinates grouped by object; *held-out "
        "accuracy*: a new exploration takes the object of the training winner nearest to its "
        "winner.", "",
        "## Table", "", *rows, "",
        f"Paper (seed 000 section 7): {PAPER['multiplicative']['note']} (multiplicative); "
        f"{PAPER['additive']['note']} (additive).", "",
        "Most frequent confusions (an exploration whose nearest neighbour on the map is another "
        "object, counted over seeds):", "", *confusion_lines, "",
        "## Where the object information goes", "",
        "Leave-one-out 1-NN accuracy by object of each exploration's summed (unit-length) "
        "per-grasp vector at each stage: the hand code (6 joints x population code), the 45 "
        "pressures, the outputs of map1, map2, map2's output pooled by map3's row arbor, "
        "map3 (= the STM), and the SOM winners.", "",
        *stage_rows, "",
        "## Fig. 5", "", link(fig5), "", link(held_fig) if held_fig else "", "",
        "## The additive variant with more neurons (the paper's open question)", "",
        *sweep_rows, "", link(sweep_fig), "",
        f"Wall time: {results['wall_s']:.0f} s (recording {results['record_s']:.0f} s, models "
        f"{results['models_s']:.0f} s on {config.workers} worker(s)).", "",
    ])  # fmt: skip
    return atomic_write_text(out / "report.md", text)
