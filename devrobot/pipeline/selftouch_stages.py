"""`devrobot train som|mrfsom|bal|filter` and `devrobot evaluate selftouch`: one stage of the
self-touch pipeline at a time, with the experiment's settings.

Every stage takes its settings from one place, `devrobot.config.SelfTouchConfig` (or a TOML file
of it such as `experiments/selftouch.toml`), overridden by the options the user gives, and
says which it used. Each model is trained with the seed an experiment of the same `--seed`
gives it (`selftouch.model_seeds`), so the step-by-step commands rebuild the experiment's
models exactly. The figure a stage prints is the one `evaluate` reports for that model, on the
validation split (the test split is for `evaluate`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from devrobot.config import ConfigError, SelfTouchConfig, load_config, replace
from devrobot.icub import SKIN_PARTS
from devrobot.pipeline import selftouch as st

__all__ = ["evaluate_stage", "stage_config", "train_stage"]

Progress = Callable[[str], None]
MODEL_FILES = {"som": "som-{}.npz", "mrfsom": "mrfsom-{}.npz", "bal": "bal-{}.npz"}
STAGE_PARTS = {"som": tuple(st.CHAINS), "mrfsom": tuple(st.MRF_REGIONS), "bal": SKIN_PARTS}


def _quiet(_: str) -> None:
    return None


def stage_config(config_file: str | None) -> tuple[SelfTouchConfig, str]:
    """The self-touch settings and where they come from."""
    if config_file:
        return load_config(config_file, SelfTouchConfig), str(config_file)
    return SelfTouchConfig(), "devrobot.config.SelfTouchConfig defaults"


def _settings_line(stage: str, settings: Any, source: str, overrides: Mapping[str, Any]) -> str:
    values = ", ".join(
        f"{f.name}={getattr(settings, f.name)!r}" for f in dataclasses.fields(settings)
    )
    changed = f"; from the command line: {dict(overrides)}" if overrides else ""
    return f"train {stage}: settings of {source}{changed}: {values}"


def _parts(stage: str, part: str | None) -> tuple[str, ...]:
    choices = STAGE_PARTS[stage]
    if part in (None, "all"):
        return choices
    if part not in choices:
        raise ConfigError(
            f"train {stage}: --part must be one of {list(choices)} or all, not {part!r}"
        )
    return (part,)


def _model_file(out: str | None, stage: str, name: str, several: bool) -> Path:
    """`--out` is a directory when a stage writes several models, else a file path (its
    suffix added if missing)."""
    if not out:
        raise ConfigError(f"train {stage} needs --out PATH")
    suffix = ".keras" if stage == "filter" else ".npz"
    path = Path(out)
    if several or path.is_dir():
        path = path / (MODEL_FILES[stage].format(name) if stage != "filter" else "filter.keras")
    elif path.suffix != suffix:
        path = path.with_name(path.name + suffix)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _missing_maps(models: st.SelfTouchModels, dataset: str, models_dir: Path) -> str | None:
    missing = [n for n in models.missing() if n.startswith(("som", "mrfsom"))]
    if not missing:
        return None
    commands = []
    for name in missing:
        stage, part = name.split(" ")
        source = f" {dataset}" if stage == "som" else ""
        commands.append(f"  devrobot train {stage}{source} --part {part} --out {models_dir}")
    return (
        f"train bal needs the four SOMs and both MRF-SOMs in {models_dir}; missing: "
        f"{', '.join(missing)}. Make them with:\n" + "\n".join(commands)
    )


def train_stage(
    stage: str,
    dataset: str | None,
    *,
    out: str | None,
    part: str | None = None,
    models_dir: str | None = None,
    config_file: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    grid: tuple[int, int] | None = None,
    seed: int = 1,
    progress: Progress = _quiet,
) -> list[str]:
    """Train the models of one stage and write them; returns the lines to print."""
    from devrobot.io.dataset_files import read_dataset

    config, source = stage_config(config_file)
    overrides = dict(overrides or {})
    settings = replace(getattr(config, stage), **overrides) if overrides else getattr(config, stage)
    seeds = st.model_seeds(seed)
    lines = [_settings_line(stage, settings, source, overrides)]
    if stage == "mrfsom":
        parts = _parts(stage, part)
        for kind in parts:
            model = st.train_mrfsom(kind, settings, seeds[f"mrfsom {kind}"], grid=grid)
            path = st.save_mrfsom(_model_file(out, stage, kind, len(parts) > 1), model, kind)
            sizes = list(getattr(settings, f"{kind}_sizes"))
            lines.append(f"train mrfsom: {kind} {model.grid[0]}x{model.grid[1]}, {settings.epochs} "
                         f"epochs on every synthetic touch of sizes {sizes} -> {path}")  # fmt: skip
        return lines
    if not dataset:
        raise ConfigError(f"train {stage} needs a DATASET folder")
    data = st.touch_data(read_dataset(dataset), config.samples)
    if stage == "filter":
        model = st.train_filter(data, settings, seeds["filter"])
        path = model.save(_model_file(out, stage, "filter", False), {"role": "filter"})
        accuracy = st.filter_accuracy(st.SelfTouchModels(filter=model), data, "val")
        lines.append(f"train filter: {settings.epochs} epochs, validation accuracy "
                     f"{accuracy:.1%} -> {path}")  # fmt: skip
        return lines
    parts = _parts(stage, part)
    if stage == "som":
        for chain in parts:
            som = st.train_som(data, chain, settings, seeds[f"som {chain}"], grid=grid)
            path = st.save_som(_model_file(out, stage, chain, len(parts) > 1), som, chain)
            rows = st.som_rows(data, "val", settings)
            qe = (f"{som.quantization_error(data.joints[rows][:, list(st.CHAINS[chain])]):.5f}"
                  if len(rows) else "n/a (no validation row)")  # fmt: skip
            lines.append(f"train som: {chain} {som.grid[0]}x{som.grid[1]}, {settings.epochs} "
                         f"epochs, quantization error val {qe} -> {path}")  # fmt: skip
        return lines
    first = _model_file(out, stage, parts[0], len(parts) > 1)
    maps_dir = Path(models_dir) if models_dir else first.parent
    models = st.load_models(maps_dir) if maps_dir.is_dir() else st.SelfTouchModels()
    problem = _missing_maps(models, dataset, maps_dir)
    if problem:
        raise ConfigError(problem)
    models.bal_encoding = settings.encoding
    for name in parts:
        progress(f"training the {name} associator ...")
        bal = st.train_bal(data, models.soms, models.mrfsoms, name, settings, seeds[f"bal {name}"])
        path = st.save_bal(
            _model_file(out, stage, name, len(parts) > 1), bal, name, settings.encoding
        )
        one = dataclasses.replace(models, bals={name: bal})
        accuracy = st.bal_accuracy(one, data, name, "val", settings.readout)
        lines.append(
            f"train bal: {name}, encoding {settings.encoding}, hidden {settings.hidden}, "
            f"{bal.n_epochs_} epochs, validation accuracy {accuracy:.1%} -> {path}"
        )
    return lines


def evaluate_stage(
    dataset: str,
    models_dir: str,
    out: str,
    *,
    config_file: str | None = None,
    readout: str | None = None,
    renders: bool = True,
    progress: Progress = _quiet,
) -> str:
    """Score a complete model set on a dataset; writes `out/results.json` and `out/report.md`
    only when every model is there (an error names each missing one); returns the summary."""
    from devrobot.io.atomic import atomic_write_json
    from devrobot.io.dataset_files import read_dataset
    from devrobot.pipeline.selftouch_report import write_evaluation_report

    config, _ = stage_config(config_file)
    models = st.load_models(models_dir)
    missing = models.missing()
    if missing:
        raise ConfigError(
            f"evaluate selftouch: {models_dir} lacks {', '.join(missing)}; train them with "
            f"`devrobot train som|mrfsom|bal|filter ... --out {models_dir}` (README, Self-touch "
            "learning); nothing was written"
        )
    data = st.touch_data(read_dataset(dataset), config.samples)
    readout = readout or config.bal.readout
    metrics = st.evaluate_models(models, data, config.som, readout)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    record = {"dataset": str(dataset), "models": str(models_dir), "readout": readout,
              "split": data.split_info, "metrics": metrics}  # fmt: skip
    report = write_evaluation_report(
        models, data, metrics, out_dir, config.session, renders=renders, progress=progress
    )
    atomic_write_json(out_dir / "results.json", record)
    return (
        f"evaluate selftouch: complete model {metrics['complete.success_strict']:.1%} strict, "
        f"{metrics['complete.touch.success_strict'] or 0:.1%} of touch rows (1-NN baseline "
        f"{metrics['baseline.nearest_neighbour.success_strict']:.1%}, no touch "
        f"{metrics['baseline.no_touch.success']:.1%}); {out_dir / 'results.json'}, {report}"
    )
