"""Cog's hand learners, seed 002 ch. 4 (`devrobot experiment run experiments/cog_hand.toml`).

Stages (each cached in `out`, so a killed run resumes):

    record      hardness curls of `objects` (`hardness_trials` each, `hardness_seed`); held-out
                curls of `objects` + `heldout_objects` at `heldout_seed`; `slips` slip trials;
                three cog datasets (devrobot.pipeline.cog: record_*, build_cog_dataset)
    hardness    the competitive net on the training curls (Figs. 4-7, 4-8), a too-short
                training (Fig. 4-9), neurons named by the training rows' compliance class, the
                held-out curls classified (Fig. 4-10) beside majority-class and 1-NN baselines
    slip        slip trials split whole (train / val / test); the 6-{2,6,15}-1 nets trained on
                the training patterns over the learning rates (Figs. 4-11..4-13); the pair
                with the lowest validation error is the detector (Table 4.1); Table 4.2 on the
                test trials, beside majority and 1-NN baselines
    grasp       each training object's class = the net's majority class over its held-out
                curls; per class the RPN learns with `grasp_trial` in the loop (reward from the
                slip detector), then `test_trials` grasps with the learned choice on new seeds
                (Table 4.3; success = the simulator's `stable` and not `crushed`); for
                `figure_class` a table of recorded grasps per action feeds the (ξ, η) grid
                (Fig. 4-17) and the long runs (Fig. 4-18)

Layout: <out>/config.json, record/, datasets/{hardness,heldout,slip}/, models/ (hardness.npz,
slip.npz, object_classes.json, rpn.json), stages/*.json, results.json, report.md, figures/.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devrobot.config import CogHandConfig
from devrobot.io.atomic import atomic_write_json
from devrobot.models.persist import save_model
from devrobot.pipeline import cog_learning as cl
from devrobot.pipeline.experiment import (
    Progress,
    claim_experiment_dir,
    print_progress,
    software_versions,
)
from devrobot.scale.mapping import map_calls

RESULT_KEYS = (
    "hardness.heldout_accuracy", "hardness.heldout_objects_accuracy",
    "hardness.heldout_seeds_accuracy", "hardness.train_accuracy",
    "hardness.baseline.majority_accuracy", "hardness.baseline.nearest_neighbour_accuracy",
    "slip.heldout_slip_output_min", "slip.heldout_noslip_output_max", "slip.test_accuracy",
    "slip.baseline.majority_accuracy", "slip.baseline.nearest_neighbour_accuracy",
    "grasp.success_after_learning", "grasp.baseline.random_action_success", "wall_s",
)  # fmt: skip
"""The stable keys of results.json (numbers, or {mean, std, values} over classes)."""

TARGETS = {  # issue 14
    "hardness.heldout_accuracy": (">=", 0.90),
    "slip.heldout_slip_output_min": (">=", 0.98),
    "slip.heldout_noslip_output_max": ("<=", 0.01),
    "grasp.success_after_learning": (">=", 0.90),
}


@dataclass
class Backend:
    """The simulation side (devrobot.pipeline.cog); tests pass a synthetic one."""

    record_hardness: object
    record_slips: object
    build_cog_dataset: object
    grasp_trial: object
    n_actions: int
    read_frame: object

    @classmethod
    def simulation(cls) -> Backend:
        from devrobot.pipeline import cog

        return cls(cog.record_hardness, cog.record_slips, cog.build_cog_dataset,
                   cog.grasp_trial, len(cog.GRASP_ACTIONS), read_cog_frame)  # fmt: skip


def read_cog_frame(path):
    """The rows of a cog dataset directory (an error names it when it is of another kind)."""
    from devrobot.io.dataset_files import read_dataset

    dataset = read_dataset(path)
    if dataset.kind != "cog":
        raise ValueError(f"{path}: a {dataset.kind} dataset, expected a cog one")
    return dataset.frame


def _cached(path: Path, compute):
    if path.exists():
        return json.loads(path.read_text())
    value = compute()
    atomic_write_json(path, value)
    return value


def record(config: CogHandConfig, out: Path, backend: Backend, progress: Progress) -> dict:
    """The three datasets (built once; a dataset directory that exists is reused)."""
    w = config.workers
    jobs = {
        "hardness": lambda d: backend.record_hardness(
            list(config.objects), config.hardness_trials, config.hardness_seed, d, workers=w),
        "heldout": lambda d: backend.record_hardness(
            [*config.objects, *config.heldout_objects], config.heldout_trials,
            config.heldout_seed, d, workers=w),
        "slip": lambda d: backend.record_slips(config.slip_object, config.slips,
                                               config.slip_seed, d, workers=w),
    }  # fmt: skip
    frames = {}
    for name, job in jobs.items():
        dataset = out / "datasets" / name
        if not dataset.exists():
            started = time.perf_counter()
            progress(f"record {name} ...")
            runs = job(out / "record" / name)
            backend.build_cog_dataset(runs, dataset, seed=config.seed)
            progress(f"record {name}: {len(runs)} run(s) in {time.perf_counter() - started:.0f} s")
        frames[name] = backend.read_frame(dataset)
    return frames


def hardness_stage(config: CogHandConfig, frames: dict, models: Path, progress) -> dict:
    train = cl.hardness_features(frames["hardness"], "hardness dataset")
    test = cl.hardness_features(frames["heldout"], "held-out hardness dataset")
    test = test[test["compliance"] >= 0]
    net = cl.fit_hardness(train, config.competitive, config.seed)
    short = config.competitive.confused_epochs
    confused = cl.fit_hardness(train, config.competitive, config.seed, short, "uniform")
    save_model(models / "hardness.npz", net, {"seed": config.seed, "stage": "hardness"})
    Xtr, ytr = train[["dt", "force"]].to_numpy(float), train["compliance"].to_numpy()
    Xte, yte = test[["dt", "force"]].to_numpy(float), test["compliance"].to_numpy()
    pred = net.predict_class(Xte)
    unseen = test["object"].isin(config.heldout_objects).to_numpy()
    acc = lambda sel: float(np.mean(pred[sel] == yte[sel])) if sel.any() else None  # noqa: E731
    object_class = {
        obj: cl.majority(pred[(test["object"] == obj).to_numpy()])
        for obj in config.objects if (test["object"] == obj).any()
    }  # fmt: skip
    atomic_write_json(models / "object_classes.json", object_class)
    result = {
        "train": train.to_dict("list"), "test": test.assign(predicted=pred).to_dict("list"),
        "prototypes": net.prototypes_.tolist(), "neuron_class": net.neuron_class_.tolist(),
        "history": net.history_, "confused_prototypes": confused.prototypes_.tolist(),
        "confused_neuron_class": confused.neuron_class_.tolist(),
        "train_accuracy": float(np.mean(net.predict_class(Xtr) == ytr)),
        "heldout_accuracy": acc(np.ones(len(test), bool)),
        "heldout_objects_accuracy": acc(unseen), "heldout_seeds_accuracy": acc(~unseen),
        "baseline_majority": float(np.mean(yte == cl.majority(ytr))),
        "baseline_nearest_neighbour": float(np.mean(cl.nearest_neighbour(Xtr, ytr, Xte) == yte)),
        "object_class": object_class,
        "neurons_used": int(len(set(net.predict(Xtr).tolist()))),
    }  # fmt: skip
    progress(f"hardness: held-out accuracy {result['heldout_accuracy']:.1%} "
             f"(1-NN {result['baseline_nearest_neighbour']:.1%}, majority "
             f"{result['baseline_majority']:.1%}) over {len(test)} curls")  # fmt: skip
    return result


def slip_stage(config: CogHandConfig, frames: dict, models: Path, progress) -> dict:
    rows = cl.slip_rows(frames["slip"], "slip dataset")
    s = config.slip
    rng = np.random.default_rng([config.seed, 7])
    train_ids, val_ids, test_ids = cl.split_trials(rows.trial, s.val_share, s.test_share, rng)
    train, val, test = rows.take(train_ids), rows.take(val_ids), rows.take(test_ids)
    sweep = cl.slip_sweep(train, val, s, config.seed, progress)
    best = min(sweep, key=lambda e: (e["val_error"], e["epochs"]))
    net = best["net"]
    net.save(models / "slip.npz", {"seed": config.seed, "second_hidden": best["second_hidden"],
                                   "learning_rate": best["learning_rate"]})  # fmt: skip
    table = cl.table_4_2(net, test)
    slip_rows_out = [r["output"] for r in table if r["slipped"]]
    still_rows_out = [r["output"] for r in table if not r["slipped"]]
    out_test = net.predict_proba(test.X) if len(test.X) else np.zeros(0)
    nn = cl.nearest_neighbour(train.X, train.y, test.X) if len(test.X) else np.zeros(0)
    table_4_1 = []
    for second in s.second_hidden:
        entries = [e for e in sweep if e["second_hidden"] == second]
        pick = min(entries, key=lambda e: (e["val_error"], e["epochs"]))
        table_4_1.append({"second_hidden": second, "learning_rate": pick["learning_rate"],
                          "val_error": pick["val_error"], "epochs": pick["epochs"],
                          "converged": pick["converged"]})  # fmt: skip
    _, _, conflicting = cl.unique_patterns(train.X, train.y)
    result = {
        "trials": {"train": train_ids.tolist(), "val": val_ids.tolist(),
                   "test": test_ids.tolist()},
        "rows": {"train": len(train.X), "val": len(val.X), "test": len(test.X)},
        "train_patterns": int(len(np.unique(train.X, axis=0))),
        "conflicting_patterns": conflicting,
        "sweep": [{k: v for k, v in e.items() if k != "net"} for e in sweep],
        "chosen": {"second_hidden": best["second_hidden"], "learning_rate": best["learning_rate"]},
        "table_4_1": table_4_1, "table_4_2": table,
        "heldout_slip_output_min": min(slip_rows_out) if slip_rows_out else None,
        "heldout_noslip_output_max": max(still_rows_out) if still_rows_out else None,
        "test_accuracy": float(np.mean((out_test >= 0.5) == test.y)) if len(test.y) else None,
        "test_slip_share": float(test.y.mean()) if len(test.y) else None,
        "baseline_majority": float(np.mean(test.y == cl.majority(train.y))) if len(test.y)
        else None,
        "baseline_nearest_neighbour": float(np.mean(nn == test.y)) if len(test.y) else None,
    }  # fmt: skip
    progress(f"slip: 6-6-{best['second_hidden']}-1 at eta {best['learning_rate']:g}; test "
             f"accuracy {result['test_accuracy']}, slip output min "
             f"{result['heldout_slip_output_min']}, no-slip max "
             f"{result['heldout_noslip_output_max']}")  # fmt: skip
    return result


def _learn_class(args) -> dict:
    h, objects, backend, slip_path, settings, n_classes, seed, grasp_seed = args
    from devrobot.models.backprop import MomentumMLP
    from devrobot.models.persist import load_model

    slip_net = load_model(slip_path, MomentumMLP)[0] if slip_path else None
    return cl.learn_class(h, objects, backend.grasp_trial, slip_net, settings, n_classes,
                          backend.n_actions, seed, grasp_seed)  # fmt: skip


def grasp_stage(config: CogHandConfig, hardness: dict, out: Path, backend: Backend,
                progress) -> dict:  # fmt: skip
    """RPN learning per class (classes in `workers` processes), Table 4.3, Figs. 4-17/4-18."""
    g = config.grasp
    models = out / "models"
    by_class: dict[int, list[str]] = {}
    for obj, h in hardness["object_class"].items():
        if h >= 0:
            by_class.setdefault(int(h), []).append(obj)
    n_classes = config.competitive.n_neurons
    jobs = [(h, objs, backend, models / "slip.npz", g, n_classes, config.seed, config.grasp_seed)
            for h, objs in sorted(by_class.items())]  # fmt: skip
    progress(f"grasp: RPN on {len(jobs)} classes x {g.learning_trials} + {g.test_trials} grasps")
    classes = map_calls(_learn_class, jobs, workers=config.workers)
    from devrobot.models.backprop import MomentumMLP
    from devrobot.models.persist import load_model

    slip_net = load_model(models / "slip.npz", MomentumMLP)[0]
    figure_class = min(by_class, key=lambda h: (abs(h - g.figure_class), h))
    objs = by_class[figure_class]
    table: dict[int, list[float]] = {}
    stable: list[bool] = []
    for a in range(backend.n_actions):
        for t in range(g.table_trials):
            seed = config.grasp_seed + 90_000 + 100 * a + t
            outcome = cl.grasp_outcome(backend.grasp_trial(objs[t % len(objs)], a, seed), slip_net)
            table.setdefault(a, []).append(outcome["reward"])
            stable.append(outcome["success"])
    grid = cl.replay_runs(table, g.grid, g.grid_steps, backend.n_actions, config.seed)
    long_runs = cl.replay_runs(table, g.long_runs, g.long_steps, backend.n_actions, config.seed)
    rows = []
    for c in classes:
        actions = [t["action"] for t in c["test"]]
        for a in sorted(set(actions)):
            won = [t["success"] for t in c["test"] if t["action"] == a]
            crushed = [t["crushed"] for t in c["test"] if t["action"] == a]
            rows.append({"class": c["class"], "action": a, "successful": int(sum(won)),
                         "crushed": int(sum(crushed)), "trials": len(won)})  # fmt: skip
    success = [c["success"] for c in classes]
    learning = [t for c in classes for t in c["learning"]]
    ok = np.array([t["success"] for t in learning], dtype=bool)
    s_out = np.array([t["slip_output"] for t in learning])
    # does the slip network's S(x) tell the failed grasps from the good ones (the reward's use)?
    s_gap = float(s_out[~ok].mean() - s_out[ok].mean()) if ok.any() and (~ok).any() else None
    atomic_write_json(models / "rpn.json", {"classes": {str(c["class"]): c["probabilities"]
                                                        for c in classes}})  # fmt: skip
    result = {
        "classes": classes, "table_4_3": rows, "figure_class": figure_class,
        "reward_table": {str(a): v for a, v in table.items()}, "grid": grid,
        "long_runs": long_runs,
        "success_after_learning": {"mean": float(np.mean(success)),
                                   "std": float(np.std(success)), "values": success},
        "baseline_random_action_success": float(np.mean(stable)),
        "learning_success_share": float(ok.mean()) if len(ok) else None,
        "slip_output_failed_minus_successful": s_gap,
    }  # fmt: skip
    progress(f"grasp: success after learning {np.mean(success):.1%} over {len(classes)} "
             f"classes (random action {np.mean(stable):.1%})")  # fmt: skip
    return result


def run_cog_experiment(config: CogHandConfig, out, *, figures: bool = True,
                       progress: Progress = print_progress,
                       backend: Backend | None = None) -> dict:  # fmt: skip
    """Every stage (resuming), results.json and the report; returns the results."""
    out = Path(out)
    record_ = claim_experiment_dir(out, config)
    backend = backend or Backend.simulation()
    started = time.perf_counter()
    models = out / "models"
    models.mkdir(exist_ok=True)
    frames = record(config, out, backend, progress)
    stages = out / "stages"
    stages.mkdir(exist_ok=True)
    hardness = _cached(stages / "hardness.json",
                       lambda: hardness_stage(config, frames, models, progress))  # fmt: skip
    slip = _cached(stages / "slip.json", lambda: slip_stage(config, frames, models, progress))
    grasp = _cached(stages / "grasp.json",
                    lambda: grasp_stage(config, hardness, out, backend, progress))  # fmt: skip
    metrics = {
        "hardness.heldout_accuracy": hardness["heldout_accuracy"],
        "hardness.heldout_objects_accuracy": hardness["heldout_objects_accuracy"],
        "hardness.heldout_seeds_accuracy": hardness["heldout_seeds_accuracy"],
        "hardness.train_accuracy": hardness["train_accuracy"],
        "hardness.baseline.majority_accuracy": hardness["baseline_majority"],
        "hardness.baseline.nearest_neighbour_accuracy": hardness["baseline_nearest_neighbour"],
        "slip.heldout_slip_output_min": slip["heldout_slip_output_min"],
        "slip.heldout_noslip_output_max": slip["heldout_noslip_output_max"],
        "slip.test_accuracy": slip["test_accuracy"],
        "slip.baseline.majority_accuracy": slip["baseline_majority"],
        "slip.baseline.nearest_neighbour_accuracy": slip["baseline_nearest_neighbour"],
        "grasp.success_after_learning": grasp["success_after_learning"],
        "grasp.baseline.random_action_success": grasp["baseline_random_action_success"],
        "grasp.slip_output_failed_minus_successful": grasp.get(
            "slip_output_failed_minus_successful"
        ),
    }
    results = {
        "name": config.name,
        "config": record_["config"],
        **_nested(metrics),
        "metrics": metrics,
        "targets": _targets(metrics),
        "split": {
            "hardness": {
                "train": f"objects at seed {config.hardness_seed}",
                "heldout": f"heldout_objects and objects at seed {config.heldout_seed}",
            },
            "slip": {"unit": "trial", **slip["trials"]},
            "grasp": "learning and test grasps on disjoint seeds",
        },  # fmt: skip
        "software": software_versions(),
        "wall_s": time.perf_counter() - started,
    }
    atomic_write_json(out / "results.json", results)
    if figures:
        from devrobot.pipeline.cog_report import write_cog_report

        write_cog_report(config, out, results, hardness, slip, grasp, progress=progress)
    return results


def _nested(metrics: dict) -> dict:
    """{"hardness": {"heldout_accuracy": ..., "baseline": {...}}, ...} from dotted keys."""
    out: dict = {}
    for key, value in metrics.items():
        node = out
        *heads, last = key.split(".")
        for head in heads:
            node = node.setdefault(head, {})
        node[last] = value
    return out


def _targets(metrics: dict) -> dict:
    out = {}
    for key, (comparison, target) in TARGETS.items():
        value = metrics.get(key)
        value = value["mean"] if isinstance(value, dict) else value
        if value is not None:
            met = value >= target if comparison == ">=" else value <= target
            out[key] = {"value": value, "target": f"{comparison} {target:g}", "met": bool(met)}
    return out


def summary_line(results: dict, out: Path, wall_s: float) -> str:
    h, s, g = results["hardness"], results["slip"], results["grasp"]
    fmt = lambda v: "n/a" if v is None else f"{v:.3f}"  # noqa: E731
    return (
        f"experiment {results['name']}: hardness held-out {h['heldout_accuracy']:.0%} (1-NN "
        f"{h['baseline']['nearest_neighbour_accuracy']:.0%}); slip output min "
        f"{fmt(s['heldout_slip_output_min'])} on slips, max {fmt(s['heldout_noslip_output_max'])}"
        f" otherwise; grasp success after learning {g['success_after_learning']['mean']:.0%} "
        f"(random action {g['baseline']['random_action_success']:.0%}); {wall_s:.0f} s -> "
        f"{out / 'results.json'}"
    )


def _compliance_class(name: str) -> int:
    """Ground-truth compliance class of an object (the simulation's object ladder)."""
    try:
        from devrobot.pipeline.cog import compliance_class
    except ImportError:
        from devrobot.sim.cog_scene import compliance_class
    return int(compliance_class(name))


def grasp_learn(seed: int, out, *, models=None, objects: tuple[str, ...] | None = None,
                settings=None, workers: int = 1, backend: Backend | None = None,
                classes_of=None) -> str:  # fmt: skip
    """`devrobot cog grasp-learn`: the RPN loop on its own, per hardness class.

    With `models` (an experiment's models/ folder): classes from its object_classes.json and
    the reward from its slip network (slip.npz); without: the objects' ground-truth compliance
    classes and S(x) = 1 if the simulator saw the object slip, else 0. Writes rpn.json (learned
    probabilities per class), curves.json (weights per grasp), figures/rpn-curves.png and
    summary.json into `out`; returns the one-line summary."""
    config = CogHandConfig()
    settings = settings or config.grasp
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    backend = backend or Backend.simulation()
    objects = tuple(objects or config.objects)
    slip_path = None
    if models is not None:
        models = Path(models)
        try:
            classes = json.loads((models / "object_classes.json").read_text())
        except FileNotFoundError:
            raise FileNotFoundError(f"{models / 'object_classes.json'}: not an experiment's "
                                    "models folder (run devrobot experiment run "
                                    "experiments/cog_hand.toml first)") from None  # fmt: skip
        unknown = [o for o in objects if o not in classes]
        if unknown:
            raise ValueError(f"{models / 'object_classes.json'} has no class for {unknown}")
        classes = {o: int(classes[o]) for o in objects}
        slip_path = models / "slip.npz"
        if not slip_path.exists():
            raise FileNotFoundError(f"{slip_path}: missing")
    else:
        classes = {o: (classes_of or _compliance_class)(o) for o in objects}
        bad = [o for o, h in classes.items() if h < 0]
        if bad:
            raise ValueError(f"objects outside the compliance ladder: {bad}")
    by_class: dict[int, list[str]] = {}
    for obj, h in classes.items():
        by_class.setdefault(h, []).append(obj)
    n_classes = max(config.competitive.n_neurons, max(by_class) + 1)
    jobs = [(h, objs, backend, slip_path, settings, n_classes, seed, config.grasp_seed + seed)
            for h, objs in sorted(by_class.items())]  # fmt: skip
    started = time.perf_counter()
    runs = map_calls(_learn_class, jobs, workers=workers)
    atomic_write_json(out / "rpn.json", {
        "seed": seed, "learning_rate": settings.learning_rate, "damping": settings.damping,
        "reward": "slip network" if slip_path else "ground-truth slip",
        "classes": {str(r["class"]): {"objects": r["objects"], "probabilities": r["probabilities"]}
                    for r in runs},
    })  # fmt: skip
    atomic_write_json(out / "curves.json", {str(r["class"]): {
        "weights": r["weights"], "rewards": [t["reward"] for t in r["learning"]],
        "actions": [t["action"] for t in r["learning"]]} for r in runs})  # fmt: skip
    success = [r["success"] for r in runs]
    summary = {"success_after_learning": {"mean": float(np.mean(success)),
                                          "std": float(np.std(success)), "values": success},
               "classes": [r["class"] for r in runs],
               "chosen_actions": {str(r["class"]): sorted({t["action"] for t in r["test"]})
                                  for r in runs},
               "wall_s": time.perf_counter() - started}  # fmt: skip
    atomic_write_json(out / "summary.json", summary)
    from devrobot.pipeline.cog_report import plot_rpn_curves

    plot_rpn_curves(runs, out / "figures" / "rpn-curves.png")
    return (f"cog grasp-learn: {len(runs)} classes x {settings.learning_trials} grasps, success "
            f"after learning {np.mean(success):.0%} over {settings.test_trials} grasps per class "
            f"(reward from {'the slip network' if slip_path else 'ground-truth slip'}); "
            f"{summary['wall_s']:.0f} s -> {out / 'rpn.json'}")  # fmt: skip
