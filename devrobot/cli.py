"""The `devrobot` command.

    devrobot babble --duration 600 --seed 1 --out runs/babble1
    devrobot babble --mode sinusoidal --arm left --duration 60 --out runs/sin1
    devrobot babble --mode kinematic --samples 100000 --seed 1 --out runs/kin1
    devrobot babble --resume runs/babble1
    devrobot report runs/babble1
    devrobot demo --out runs/demo            # short babbling session + report (the main job)
    devrobot train som|mrfsom|bal|filter ...   # one self-touch model from a dataset
    devrobot evaluate selftouch DATASET --models DIR --out DIR
    devrobot experiment run experiments/selftouch.toml   # babble -> dataset -> models -> report
    devrobot bench sim|parse|som [--json] [--quick]

Every long command shows progress and ends with a one-line summary of what it wrote.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from devrobot.config import ConfigError, SessionConfig, load_config, replace

_OVERRIDES = {  # command-line option -> SessionConfig field (dotted for nested configs)
    "mode": "mode",
    "seed": "seed",
    "duration": "duration",
    "samples": "samples",
    "skin_mode": "skin.mode",
    "hand_joints": "torso.hand_joints",
    "stamp": "ports.stamp",
    "part": "sinusoidal.part",
}


def _session_config(args: argparse.Namespace) -> SessionConfig:
    config = load_config(args.config) if args.config else SessionConfig()
    changes = {
        key: getattr(args, option)
        for option, key in _OVERRIDES.items()
        if getattr(args, option) is not None
    }
    if args.arm is not None:
        if changes.get("mode", config.mode) == "sinusoidal":
            if args.arm not in ("left", "right"):
                raise ConfigError(
                    f"--arm for sinusoidal babbling must be left or right: {args.arm}"
                )
            changes["sinusoidal.arm"] = args.arm
        else:
            changes["babbling.arms"] = args.arm
    return replace(config, **changes) if changes else config


def cmd_babble(args: argparse.Namespace) -> int:
    from devrobot.session import BabbleSession

    if args.resume:
        session = BabbleSession.resume(
            args.resume,
            duration=args.duration,
            samples=args.samples,
            gui=args.gui,
            progress=not args.no_progress,
        )
    else:
        if args.out is None:
            raise ConfigError("babble needs --out DIR (or --resume DIR)")
        config = _session_config(args)
        session = BabbleSession(config, args.out, gui=args.gui, progress=not args.no_progress)
    summary = session.run()
    print(summary.line())
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from devrobot.report import write_report

    path = write_report(Path(args.run), Path(args.out) if args.out else None)
    print(f"report: {path}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job on defaults: one seed of the self-touch experiment with fewer babbling
    moves -- kinematic self-touch babbling, its dataset, every model of the pipeline trained
    with the experiment's settings (`devrobot.config.SelfTouchConfig`) and evaluated, and a
    report."""
    from devrobot.config import SelfTouchConfig
    from devrobot.io.atomic import atomic_write_text
    from devrobot.pipeline.experiment import print_progress, run_experiment
    from devrobot.report import write_report

    out = Path(args.out)
    base = SelfTouchConfig()
    config = replace(base, name="demo", seeds=(args.seed,), workers=1,
                     session=replace(base.session, samples=args.samples),
                     check_duration=base.check_duration if args.check_duration is None
                     else args.check_duration)  # fmt: skip
    progress = (lambda line: None) if args.no_progress else print_progress
    progress(f"demo: the settings of devrobot.config.SelfTouchConfig (experiments/selftouch.toml)"
             f" with 1 seed ({args.seed}) and {args.samples:,} babbling moves")  # fmt: skip
    result = run_experiment(config, out, progress=progress)
    babble = out / f"seed-{args.seed}" / "babble"
    session_report = write_report(babble)
    report = result.report or out / "results.json"
    if result.report is not None:
        link = session_report.relative_to(out)
        text = result.report.read_text()
        atomic_write_text(result.report, text.replace(
            "\n## Targets", f"\nThe babbling session itself: [{link}]({link}) (skin touch map, "
            "joint trajectories, touch timeline, renders).\n\n## Targets", 1,
        ))  # fmt: skip
    print(result.line())
    print(f"demo: {args.samples:,} babbling moves, dataset {babble.parent / 'dataset'}, "
          f"models {babble.parent / 'models'}, report {report}")  # fmt: skip
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    if args.what == "sim":
        from devrobot.bench.sim import format_bench, run_sim_bench

        result = run_sim_bench(quick=args.quick)
        text = format_bench(result)
    elif args.what == "som":
        from devrobot.bench.som import format_som_bench, run_som_bench

        result = run_som_bench(quick=args.quick)
        text = format_som_bench(result)
    else:
        from devrobot.bench.parse import format_parse_bench, run_parse_bench

        result = run_parse_bench(n_lines=5000 if args.quick else 20000)
        text = format_parse_bench(result)
    print(json.dumps(result, indent=2, sort_keys=True) if args.json else text)
    return 0


def _grid(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    rows, sep, cols = text.lower().partition("x")
    if not sep or not rows.isdigit() or not cols.isdigit() or min(int(rows), int(cols)) < 1:
        raise ConfigError(f"--grid takes ROWSxCOLS (e.g. 9x12), not {text!r}")
    return int(rows), int(cols)


def _settings_changes(args: argparse.Namespace, names: tuple[str, ...]) -> dict:
    return {name: getattr(args, name) for name in names if getattr(args, name, None) is not None}


def cmd_train(args: argparse.Namespace) -> int:
    """Train the models of one self-touch stage and write them (SPEC 6.1-6.4)."""
    from devrobot.pipeline import selftouch as st
    from devrobot.pipeline.selftouch_stages import train_stage

    if args.model == "mrfsom" and args.mask and args.part not in (None, "all"):
        if args.mask != st.MRF_REGIONS.get(args.part, args.mask):
            raise ConfigError(
                f"--mask for the {args.part} is {st.MRF_REGIONS[args.part]!r}, not {args.mask!r}"
            )
    names = {"som": ("epochs", "topology", "algorithm"), "mrfsom": ("epochs",),
             "bal": ("hidden", "epochs"), "filter": ("epochs",)}[args.model]  # fmt: skip
    lines = train_stage(
        args.model, args.dataset, out=args.out, part=args.touched or args.part,
        models_dir=args.models, config_file=args.config,
        overrides=_settings_changes(args, names), grid=_grid(args.grid), seed=args.seed,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )  # fmt: skip
    print("\n".join(lines))
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Score a directory of self-touch models on a dataset; tables, figures, results.json."""
    from devrobot.pipeline.selftouch_stages import evaluate_stage

    print(evaluate_stage(
        args.dataset, args.models, args.out, config_file=args.config, readout=args.readout,
        renders=not args.no_renders,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    ))  # fmt: skip
    return 0


def cmd_experiment(args: argparse.Namespace) -> int:
    """Run a self-touch experiment config (babble -> dataset -> models -> report)."""
    from devrobot.config import SelfTouchConfig
    from devrobot.pipeline.experiment import run_experiment

    config = load_config(args.config, SelfTouchConfig)
    if args.seeds:
        try:
            seeds = tuple(int(s) for s in args.seeds.split(","))
        except ValueError:
            raise ConfigError(f"--seeds takes a comma-separated list, not {args.seeds!r}") from None
        config = replace(config, seeds=seeds)
    out = Path(args.out) if args.out else Path("runs") / config.name
    result = run_experiment(config, out, figures=not args.no_figures)
    print(result.line())
    return 0


def _mapping(pairs: list[str] | None) -> dict[str, str] | None:
    if not pairs:
        return None
    out = {}
    for pair in pairs:
        part, sep, port = pair.partition("=")
        if not sep or not part or not port:
            raise ConfigError(
                f"--map takes PART=PORT (e.g. left_hand=/icub/skin/left_hand), not {pair!r}"
            )
        out[part] = port
    return out


# --- dataset regenerate (issue 9): datasets/<name>.toml recipes, checked against their lock ---
def cmd_dataset_regenerate(args: argparse.Namespace) -> int:
    """Re-run a dataset recipe and check the result against its lock (exit 1, naming every
    difference, if it differs), or (re)write the lock with --write-lock."""
    from devrobot.pipeline.recipes import LockMismatchError, run_recipe

    try:
        run = run_recipe(args.path, args.out, write_lock=args.write_lock, bars=sys.stderr.isatty())
    except LockMismatchError as exc:
        print(f"devrobot: error: {exc}", file=sys.stderr)
        return 1
    print(run.line())
    return 0


def cmd_dataset(args: argparse.Namespace) -> int:
    from devrobot.data.preprocess import PreprocessConfig

    if args.action == "regenerate":
        return cmd_dataset_regenerate(args)
    if args.action == "build":
        from devrobot.pipeline.datasets import build_from_dumps

        if not args.out:
            raise ConfigError("dataset build needs --out DIR")
        config = PreprocessConfig(
            normalization=args.normalization, mirror=not args.no_mirror,
            drop_duplicates=args.drop_duplicates, seed=args.seed, rows=args.rows,
            test_fraction=args.test_fraction, val_fraction=args.val_fraction,
        )  # fmt: skip
        result = build_from_dumps(
            args.path, args.out, method=args.sync, preprocess=config,
            mapping=_mapping(args.map), strict=args.strict, overwrite=args.overwrite,
        )  # fmt: skip
        print(result.line())
    elif args.action == "info":
        from devrobot.data.dataset import dataset_info

        print(dataset_info(args.path))
    elif args.action == "export":
        from devrobot.pipeline.datasets import export_thesis_json

        out = Path(args.out) if args.out else Path(args.path) / "thesis.json"
        path = export_thesis_json(args.path, out)
        print(f"export: thesis-json -> {path}")
    else:
        return _validate(args)
    return 0


def _validate(args: argparse.Namespace) -> int:
    from devrobot.io.dataset_files import read_dataset

    dataset = read_dataset(args.path)
    print(f"{args.path}: schema and card consistent, {len(dataset):,} samples")
    if not args.replay:
        return 0
    import numpy as np

    from devrobot.icub import SKIN_PARTS
    from devrobot.io.atomic import atomic_write_text
    from devrobot.sim.replay import replay_labels

    rows = np.arange(len(dataset))
    if args.limit and args.limit < len(rows):
        rows = np.sort(np.random.default_rng(0).choice(rows, size=args.limit, replace=False))
    chips = np.hstack([dataset.chips(p) for p in SKIN_PARTS])[rows]
    result = replay_labels(dataset.joints[rows], chips, rows=rows)
    worst = result.worst(args.worst)
    lines = ["row,time,label_touch,replay_touch,chips_disagreeing"]
    for k in worst:
        row = int(result.rows[k])
        lines.append(
            f"{row},{dataset.frame['time'].iat[row]:.6f},{int(result.label_touch[k])},"
            f"{int(result.replay_touch[k])},{int(result.chip_disagreements[k])}"
        )
    out = Path(args.path) / "replay_worst.csv"
    atomic_write_text(out, "\n".join(lines) + "\n")
    print(
        f"replay: {len(rows):,} samples; disagreement: touch {result.touch_disagreement_rate:.2%}"
        f", touched parts {result.part_disagreement_rate:.2%}, some chip "
        f"{result.chip_disagreement_rate:.2%}; worst {len(worst)} -> {out}"
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="devrobot", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    b = sub.add_parser("babble", help="run a babbling session that records yarpdatadumper dumps")
    b.add_argument("--out", help="output folder (one yarpdatadumper folder per port inside)")
    b.add_argument("--resume", metavar="DIR", help="continue a killed or finished session")
    b.add_argument("--config", help="TOML file with SessionConfig tables")
    b.add_argument("--mode", choices=["random", "sinusoidal", "kinematic"])
    b.add_argument("--duration", type=float, help="simulated seconds (random, sinusoidal)")
    b.add_argument("--samples", type=int, help="configurations (kinematic)")
    b.add_argument("--seed", type=int)
    b.add_argument("--arm", choices=["left", "right", "both", "alternate"])
    b.add_argument("--part", choices=["arm", "hand"], help="sinusoidal: joints 0-6 or 7-15")
    b.add_argument("--skin-mode", choices=["pressure", "icubsim"])
    b.add_argument("--hand-joints", choices=["all", "spread", "none"])
    b.add_argument("--stamp", choices=["tx", "rx", "tx+rx"], help="data.log time stamps")
    b.add_argument("--gui", action="store_true", help="show the PyBullet window (real time)")
    b.add_argument("--no-progress", action="store_true")
    b.set_defaults(func=cmd_babble)

    r = sub.add_parser("report", help="write report.md with figures for a run folder")
    r.add_argument("run")
    r.add_argument("--out", help="report folder (default RUN/report)")
    r.set_defaults(func=cmd_report)

    d = sub.add_parser(
        "demo", help="main job: short babbling session -> dataset -> every model -> report"
    )
    d.add_argument("--out", default="runs/demo")
    d.add_argument("--samples", type=int, default=4000,
                   help="kinematic babbling moves (settled poses) of the one seed")  # fmt: skip
    d.add_argument("--check-duration", type=float,
                   help="simulated s of dynamic babbling that check the labels (0: none; "
                   "default: the experiment's)")  # fmt: skip
    d.add_argument("--seed", type=int, default=1)
    d.add_argument("--no-progress", action="store_true")
    d.set_defaults(func=cmd_demo)

    ds = sub.add_parser("dataset", help="build, describe, validate or export a dataset")
    ds.add_argument("action", choices=["build", "info", "validate", "export", "regenerate"])
    ds.add_argument("path", help="build: a run folder with dumps; else: a dataset folder")
    ds.add_argument("--out", help="build: dataset folder; export: output file")
    ds.add_argument("--sync", choices=["interpolate", "thesis"], default="interpolate")
    ds.add_argument("--normalization", choices=["thesis", "icubsim"], default="thesis")
    ds.add_argument("--no-mirror", action="store_true", help="do not add left/right mirrors")
    ds.add_argument("--drop-duplicates", action="store_true")
    ds.add_argument("--seed", type=int, default=0, help="train/val/test split seed")
    ds.add_argument("--rows", choices=["settled", "all"], default="settled",
                    help="build: one row per babbling move (its settled pose) or every skin "
                    "sample")  # fmt: skip
    ds.add_argument("--test-fraction", type=float, default=0.2,
                    help="build: share of the moves held out for test")  # fmt: skip
    ds.add_argument("--val-fraction", type=float, default=0.2,
                    help="build: share of the remaining moves held out for val")  # fmt: skip
    ds.add_argument("--map", action="append", metavar="PART=PORT", help="explicit port of a part")
    ds.add_argument("--strict", action="store_true", help="any bad dump line is an error")
    ds.add_argument("--overwrite", action="store_true")
    ds.add_argument("--replay", action="store_true", help="validate: re-check labels in sim")
    ds.add_argument("--limit", type=int, help="validate --replay: at most this many samples")
    ds.add_argument("--worst", type=int, default=20, help="validate: offenders to write")
    ds.add_argument("--format", choices=["thesis-json"], default="thesis-json")
    # dataset regenerate RECIPE (devrobot.pipeline.recipes): one block
    ds.add_argument(
        "--write-lock", action="store_true", help="regenerate: (re)write the lock, do not check"
    )
    ds.epilog = (
        "regenerate RECIPE [--out DIR] [--write-lock]: re-run the babbling and build of a "
        "dataset recipe (datasets/NAME.toml) into DIR (default runs/datasets/NAME; a killed run "
        "resumes) and check the result against datasets/NAME.lock.json"
    )
    ds.set_defaults(func=cmd_dataset)

    t = sub.add_parser("train", help="train one self-touch model (SOM, MRF-SOM, BAL, filter)")
    t.add_argument("model", choices=["som", "mrfsom", "bal", "filter"])
    t.add_argument("dataset", nargs="?", help="dataset folder (not needed for mrfsom)")
    t.add_argument("--part", help="som: left_forearm|left_hand|right_forearm|right_hand|all; "
                   "mrfsom: forearm|hand|all; bal: a skin part or all (default all)")  # fmt: skip
    t.add_argument("--touched", help="bal: the touched skin part it predicts (or all)")
    t.add_argument("--grid", help="map size ROWSxCOLS (som, mrfsom)")
    t.add_argument("--mask", choices=["quadrants", "fingers_palm"], help="mrfsom regions")
    t.add_argument("--topology", choices=["rectangular", "hexagonal"])
    t.add_argument("--algorithm", choices=["online", "batch"])
    t.add_argument("--epochs", type=int)
    t.add_argument("--hidden", type=int, help="bal: hidden units")
    t.add_argument("--models", help="bal: folder with the SOMs and MRF-SOMs (default: --out's)")
    t.add_argument("--config", help="SelfTouchConfig TOML (default: the built-in defaults, "
                   "which experiments/selftouch.toml uses)")  # fmt: skip
    t.add_argument("--seed", type=int, default=1, help="run seed (the experiment's seed S "
                   "trains the same models)")  # fmt: skip
    t.add_argument("--out", help="model file (.npz; filter: .keras), or a folder with --part all")
    t.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="score trained models on a dataset, with figures")
    ev.add_argument("what", choices=["selftouch"])
    ev.add_argument("dataset")
    ev.add_argument("--models", required=True, help="folder with every model file")
    ev.add_argument("--out", required=True, help="report folder")
    ev.add_argument("--no-renders", action="store_true", help="skip the PyBullet renders")
    ev.add_argument("--config", help="SelfTouchConfig TOML (default: the built-in defaults)")
    ev.add_argument(
        "--readout", choices=["winner", "threshold"],
        help="BAL output rule (default: the config's); threshold = the thesis' (every unit "
        "above 0.4)",
    )  # fmt: skip
    ev.set_defaults(func=cmd_evaluate)

    ex = sub.add_parser("experiment", help="run an experiment config end to end")
    ex.add_argument("action", choices=["run"])
    ex.add_argument("config", help="TOML file (see experiments/selftouch.toml)")
    ex.add_argument("--out", help="output folder (default runs/<name>); a killed run resumes")
    ex.add_argument("--seeds", help="comma-separated seeds replacing the config's")
    ex.add_argument("--no-figures", action="store_true", help="results.json only, no report")
    ex.set_defaults(func=cmd_experiment)

    be = sub.add_parser("bench", help="measure the performance figures")
    be.add_argument("what", choices=["sim", "parse", "som"])
    be.add_argument("--json", action="store_true", help="machine-readable output")
    be.add_argument("--quick", action="store_true", help="smaller sizes (seconds, not a minute)")
    be.set_defaults(func=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, FileExistsError, FileNotFoundError, ValueError) as exc:
        print(f"devrobot: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("devrobot: interrupted; `devrobot babble --resume DIR` continues", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
