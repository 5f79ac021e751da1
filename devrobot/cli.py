"""The `devrobot` command: babble, report, demo, dataset, train, evaluate, experiment, grasp,
bench (`EXAMPLES` lists one line of each; `devrobot --help` prints them).

Every long command shows progress on stderr (`--no-progress` silences it) and ends with a
one-line summary of what it wrote on stdout. Errors are one line on stderr, exit code 2; an
interrupted command says how to continue.

Each command and action has its own sub-parser (`build_parser`); adding an action is one
`_command(...)` call with its options and the function that runs it.
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import sys
import textwrap
import time
from collections.abc import Callable
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from devrobot.config import ConfigError, SelfTouchConfig, SessionConfig, load_config, replace
from devrobot.icub import CHAIN_JOINTS, SIDES, SKIN_PARTS

EXAMPLES = """\
  devrobot babble --duration 600 --seed 1 --out runs/babble1
  devrobot babble --mode sinusoidal --arm left --duration 60 --out runs/sin1
  devrobot babble --mode kinematic --samples 100000 --seed 1 --out runs/kin1
  devrobot babble --resume runs/babble1
  devrobot report runs/babble1
  devrobot demo --out runs/demo          # short babbling session -> dataset -> models -> report
  devrobot dataset build|info|validate|export|regenerate PATH ...
  devrobot train som|mrfsom|bal|filter ...   # one self-touch model from a dataset
  devrobot evaluate selftouch DATASET --models DIR --out DIR
  devrobot experiment run experiments/selftouch.toml   # babble -> dataset -> models -> report
  devrobot grasp learn --object sphere-60 --seed 1 --out runs/grasp1   # the tendon hand learns
  devrobot grasp evolve --generations 30 --population 24 --out runs/evo1
  devrobot cog hardness --objects 8 --trials 10 --seed 1 --out runs/cog-hard   # Cog's hand
  devrobot experiment run experiments/grasp_ligand.toml  # grasp learning, evolution, report
  devrobot train tmpsom runs/haptic-all --variant multiplicative --out models/tmpsom-mul
  devrobot experiment run experiments/haptic_tmpsom.toml  # T-MPSOM haptic recognition, Fig. 5
  devrobot bench sim|parse|som|hand [--json] [--quick]
  devrobot babble --sessions 8 --workers 2 --seed 1 --out runs/big   # 8 seeded sessions
  devrobot sweep experiments/bal_sweep.toml --workers 2   # or --ray auto
  devrobot ecs handover --model models/ecs-cnn --object egg --trials 20   # live ECS loops
  devrobot ecs ballhit --model models/ecs-cnn --trials 6"""

DESCRIPTION = (
    "Developmental robotics in PyBullet: an iCub-like torso with per-chip skin babbles and "
    "touches itself, its ports are recorded as yarpdatadumper dumps, the dumps become a "
    "dataset, and the self-touch models of the offline pipeline (SOM, MRF-SOM, BAL, touch "
    "filter) are trained and evaluated on it; a tendon-driven hand learns to grasp with a "
    "ligand-receptor network whose specification is evolved."
)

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

    if args.sessions is not None:  # many seeded sessions (devrobot.scale)
        from devrobot.scale.cli import babble_many

        return babble_many(args, _session_config(args))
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
    elif args.what == "hand":
        from devrobot.bench.hand import format_hand_bench, run_hand_bench

        result = run_hand_bench(quick=args.quick)
        text = format_hand_bench(result)
    elif args.what == "haptic":
        from devrobot.bench.haptic import format_haptic_bench, run_haptic_bench

        result = run_haptic_bench(quick=args.quick)
        text = format_haptic_bench(result)
    elif args.what == "cog":
        from devrobot.bench.cog import format_cog_bench, run_cog_bench

        result = run_cog_bench(quick=args.quick)
        text = format_cog_bench(result)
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


_GRID = re.compile(r"^\s*([+-]?\d+)\s*[xX]\s*([+-]?\d+)\s*$")


def _grid(text: str | None) -> tuple[int, int] | None:
    """`--grid ROWSxCOLS` -> (rows, cols); both sides must be >= 1."""
    if text is None:
        return None
    match = _GRID.match(text)
    if match is None:
        raise ConfigError(f"--grid takes ROWSxCOLS (e.g. 9x12), not {text!r}")
    rows, cols = int(match.group(1)), int(match.group(2))
    bad = [f"{name} {value}" for name, value in (("rows", rows), ("cols", cols)) if value < 1]
    if bad:
        raise ConfigError(f"--grid {text}: each side must be >= 1, got {' and '.join(bad)}")
    return rows, cols


def _stderr_lines(enabled: bool) -> Callable[[str], None]:
    """A stage's progress lines on stderr (stdout keeps the summary), or nothing."""
    if not enabled:
        return lambda line: None
    return lambda line: print(line, file=sys.stderr, flush=True)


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
        progress=_stderr_lines(not args.no_progress),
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
    """Run an experiment config: self-touch (babble -> dataset -> models -> report) or, with
    `kind = "grasp_ligand"`, the grasp-learning experiment of seed 004."""
    from devrobot.config import read_toml

    kind = read_toml(args.config).get("kind")
    if kind == "grasp_ligand":
        return _grasp_experiment(args)
    if kind == "haptic_tmpsom":
        return _haptic_experiment(args)
    if kind == "cog_hand":
        return _cog_experiment(args)
    if kind == "ecs":
        return _ecs_experiment(args)
    from devrobot.pipeline.experiment import run_experiment

    config = load_config(args.config, SelfTouchConfig)
    if args.seeds:
        config = replace(config, seeds=_seeds(args.seeds))
    if args.workers is not None:
        config = replace(config, workers=args.workers)
    out = Path(args.out) if args.out else Path("runs") / config.name
    with _ray_block(args):
        result = run_experiment(config, out, figures=not args.no_figures)
    print(result.line())
    return 0


def _seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(s) for s in text.split(","))
    except ValueError:
        raise ConfigError(f"--seeds takes a comma-separated list, not {text!r}") from None


def _grasp_experiment(args: argparse.Namespace) -> int:
    from devrobot.config import GraspExperimentConfig
    from devrobot.pipeline.grasp_experiment import run_grasp_experiment, summary_line

    config = load_config(args.config, GraspExperimentConfig)
    if args.seeds:
        config = replace(config, seeds=_seeds(args.seeds))
    if args.workers is not None:
        config = replace(config, workers=args.workers)
    out = Path(args.out) if args.out else Path("runs") / config.name
    started = time.perf_counter()
    with _ray_block(args):
        results = run_grasp_experiment(config, out, figures=not args.no_figures)
    print(summary_line(results, out, time.perf_counter() - started))
    return 0


# --- haptic recognition: the T-MPSOM chain (issue 12, Hands part 3) ---------------------------
def _haptic_experiment(args: argparse.Namespace) -> int:
    from devrobot.config import HapticExperimentConfig
    from devrobot.pipeline.haptic_experiment import run_haptic_experiment, summary_line

    config = load_config(args.config, HapticExperimentConfig)
    if args.seeds:
        config = replace(config, seeds=_seeds(args.seeds))
    out = Path(args.out) if args.out else Path("runs") / config.name
    started = time.perf_counter()
    results = run_haptic_experiment(config, out, figures=not args.no_figures)
    print(summary_line(results, out, time.perf_counter() - started))
    return 0


# --- Hands, part 4: Cog's learners (devrobot.pipeline.cog_experiment) -------------------------
def _cog_experiment(args: argparse.Namespace) -> int:
    from devrobot.config import CogHandConfig
    from devrobot.pipeline.cog_experiment import run_cog_experiment, summary_line

    if args.seeds:
        raise ConfigError("--seeds: the cog_hand experiment has one seed (`seed` in its config)")
    config = load_config(args.config, CogHandConfig)
    out = Path(args.out) if args.out else Path("runs") / config.name
    started = time.perf_counter()
    results = run_cog_experiment(config, out, figures=not args.no_figures)
    print(summary_line(results, out, time.perf_counter() - started))
    return 0


def cmd_train_tmpsom(args: argparse.Namespace) -> int:
    """Train the T-MPSOM chain (+ STM + SOM) on a haptic dataset (seed 000)."""
    from devrobot.config import HapticExperimentConfig, TMPSOMChainSettings
    from devrobot.pipeline.haptic_experiment import train_stage
    from devrobot.progress import current

    chain = (load_config(args.config, HapticExperimentConfig).chain if args.config
             else TMPSOMChainSettings())  # fmt: skip
    changes = _settings_changes(args, ("iterations", "arbor_sigma"))
    settings = replace(chain, **changes) if changes else chain
    print(train_stage(args.dataset, args.out, variant=args.variant, seed=args.seed,
                      settings=settings, split=args.split, progress=current(None)))  # fmt: skip
    return 0


def _add_train_tmpsom(models: argparse._SubParsersAction) -> None:
    from devrobot.config import TMPSOMChainSettings

    c = TMPSOMChainSettings()
    t = _command(models, "tmpsom", cmd_train_tmpsom,
                 "the T-MPSOM chain of haptic recognition (seed 000)",
                 "Train three T-MPSOMs in a chain (wrist + lift -> + hand configuration -> + "
                 "tactile; 25, 90, 1058 neurons), the STM and the 15 x 15 SOM on a haptic "
                 "dataset exactly as seed 000: 5000 grasps of randomly drawn explorations, then "
                 "the SOM on 1000 samples of the explorations' STM outputs. Writes the model "
                 "directory (chain.json, map1-3.npz, som.npz, metrics.json, fig5.png: the "
                 "centres of activity of the training explorations).",
                 parents=(_NO_PROGRESS,), progress=("train tmpsom", "grasp"))  # fmt: skip
    t.add_argument("dataset", help="haptic dataset folder (devrobot dataset build --kind "
                   "haptic), or a folder of recordings (devrobot haptic explore --out): its "
                   "dataset is built into OUT/dataset")  # fmt: skip
    t.add_argument("--variant", choices=["multiplicative", "additive"], default=c.variant,
                   help="how a neuron combines its two inputs' sums")  # fmt: skip
    t.add_argument("--out", required=True, help="model folder")
    t.add_argument("--seed", type=int, default=1, help="model seed (weights, training order)")
    t.add_argument("--iterations", type=int, help=f"training grasps (default: {c.iterations})")
    t.add_argument("--arbor-sigma", type=float,
                   help=f"arbor width in neuron spacings (default: {c.arbor_sigma})")  # fmt: skip
    t.add_argument("--split", choices=["all", "train"], default="all",
                   help="all: train and test on every exploration (the paper); train: train on "
                   "split 'train', score the other explorations as held out")  # fmt: skip
    t.add_argument("--config", help="HapticExperimentConfig TOML whose [chain] to use "
                   "(default: the built-in, as experiments/haptic_tmpsom.toml)")  # fmt: skip


def cmd_cog_grasp_learn(args: argparse.Namespace) -> int:
    """The reinforced probability net learning grasp actions per hardness class."""
    from devrobot.config import CogHandConfig
    from devrobot.pipeline.cog_experiment import grasp_learn

    config = load_config(args.config, CogHandConfig) if args.config else CogHandConfig()
    options = (("learning_trials", args.trials), ("test_trials", args.test_trials),
               ("learning_rate", args.eta), ("damping", args.xi))  # fmt: skip
    changes = {k: v for k, v in options if v is not None}
    settings = replace(config.grasp, **changes)
    objects = tuple(args.objects.split(",")) if args.objects else config.objects
    print(grasp_learn(args.seed, args.out, models=args.models, objects=objects,
                      settings=settings, workers=args.workers))  # fmt: skip
    return 0


def _add_cog_learners(sub: argparse._SubParsersAction) -> None:
    """`devrobot cog grasp-learn` (the `cog` group is shared with the hand's recordings)."""
    group = sub.choices.get("cog")
    if group is None:
        group = _command(sub, "cog", None, "Cog's hand (seed 002): recordings and learners")
        actions = _actions(group, "action")
    else:  # the hand's `cog hardness|slip` group: join its actions
        actions = next(a for a in group._actions if isinstance(a, argparse._SubParsersAction))
    gl = _command(actions, "grasp-learn", cmd_cog_grasp_learn,
                  "grasp actions by a reinforced probability net",
                  "The classified reinforced probability net (seed 002 Fig. 4-15): per hardness "
                  "class 8 action merits; each grasp (simulated) is rewarded r = -2 S(x) + 1 "
                  "from the slip network (--models) or the simulator's slip; then the learned "
                  "choice is tested on new seeds. Writes rpn.json (probabilities), curves.json, "
                  "summary.json, figures/rpn-curves.png.")  # fmt: skip
    gl.add_argument("--out", required=True, help="output folder")
    gl.add_argument("--seed", type=int, default=1, help="seed of the action choices and grasps")
    gl.add_argument("--models", help="an experiment's models/ folder (runs/cog_hand/models): "
                    "hardness classes and slip network; default: ground truth")  # fmt: skip
    gl.add_argument("--objects", help="comma-separated objects (default: cog-1 ... cog-8)")
    gl.add_argument("--trials", type=int, help="learning grasps per class (default: 30)")
    gl.add_argument("--test-trials", type=int, help="test grasps per class (default: 15)")
    gl.add_argument("--eta", type=float, help="learning rate (default: 1.0)")
    gl.add_argument("--xi", type=float, help="damping constant (default: 1.0)")
    gl.add_argument("--workers", type=int, default=1, help="classes in parallel processes")
    gl.add_argument("--config", help="CogHandConfig TOML (default: built-in)")


def cmd_grasp_learn(args: argparse.Namespace) -> int:
    """One learning run of the ligand-receptor network on the tendon hand, recorded."""
    from devrobot.pipeline.grasp_stages import (
        experiment_config,
        learn_stage,
        read_genome,
        with_cycles,
    )  # fmt: skip

    config = with_cycles(experiment_config(args.config), args.cycles)
    if args.hand:
        config = replace(config, hand=args.hand)
    spec = read_genome(args.genome) if args.genome else None
    print(learn_stage(config, args.object, args.seed, args.out, spec=spec,
                      learning=not args.no_learning, gui=args.gui,
                      progress=not args.no_progress))  # fmt: skip
    return 0


def cmd_grasp_evolve(args: argparse.Namespace) -> int:
    """Evolve the ligand-receptor network specification (CMA-ES), resumable."""
    from devrobot.pipeline.experiment import print_progress
    from devrobot.pipeline.grasp_stages import evolve_stage, experiment_config

    config = experiment_config(args.config)
    changes = {k: v for k, v in (("generations", args.generations),
                                 ("population", args.population), ("seed", args.seed),
                                 ("genes", args.genes)) if v is not None}  # fmt: skip
    config = replace(config, evolution=replace(config.evolution, **changes))
    if args.workers is not None:
        config = replace(config, workers=args.workers)
    progress = (lambda line: None) if args.no_progress else print_progress
    with _ray_block(args):
        print(evolve_stage(config, args.out, progress))
    return 0


# --- cog (Hands, part 4, issue 14): Cog's hand's recorded trials --------------------------------
def _cog_objects(spec: str) -> list[str]:
    """`--objects 8` -> the first 8 training objects (cog-1 ... cog-8); a comma list -> those
    names (unknown ones refused before anything is written)."""
    from devrobot.cog_session import check_objects
    from devrobot.sim.cog_scene import TRAINING_OBJECTS

    text = spec.strip()
    if text.isdigit():
        n = int(text)
        if not 1 <= n <= len(TRAINING_OBJECTS):
            raise ConfigError(f"--objects: a count must be 1..{len(TRAINING_OBJECTS)}, got {n}")
        return list(TRAINING_OBJECTS[:n])
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ConfigError("--objects: name a count (e.g. 8) or objects (cog-1,cog-test-a)")
    try:
        check_objects(names)
    except ValueError as exc:
        raise ConfigError(f"--objects: {exc}") from None
    return names


def _positive(value: int, flag: str) -> int:
    if value < 1:
        raise ConfigError(f"{flag} must be >= 1, got {value}")
    return value


def cmd_cog(args: argparse.Namespace) -> int:
    """`cog hardness` / `cog slip`: record Cog's trials (resumed when run again)."""
    from devrobot.cog_session import check_objects
    from devrobot.config import CogSessionConfig
    from devrobot.pipeline.cog import record_session

    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    workers = _positive(args.workers, "--workers")
    if args.action == "hardness":
        config = CogSessionConfig(kind="hardness", objects=tuple(_cog_objects(args.objects)),
                                  trials=_positive(args.trials, "--trials"), seed=args.seed,
                                  finger=args.finger)  # fmt: skip
    else:
        try:
            check_objects([args.object])
        except ValueError as exc:
            raise ConfigError(f"--object: {exc}") from None
        config = CogSessionConfig(
            kind="slip",
            objects=(args.object,),
            trials=_positive(args.slips, "--slips"),
            seed=args.seed,
        )
    summary = record_session(config, args.out, workers=workers, progress=not args.no_progress)
    print(summary.line())
    return 0


def _dataset_build_cog(args: argparse.Namespace, source: Path) -> int:
    """`dataset build --kind cog`: one row per 0.14 s sample of Cog recordings."""
    from devrobot.io.dataset_files import DatasetExistsError, read_dataset
    from devrobot.pipeline.cog import build_cog_dataset

    try:
        path = build_cog_dataset(source, args.out, seed=args.seed, overwrite=args.overwrite,
                                 test_fraction=args.test_fraction,
                                 val_fraction=args.val_fraction)  # fmt: skip
    except DatasetExistsError as exc:
        raise ConfigError(f"{exc.path} already exists; pass --overwrite to replace it") from None
    except FileNotFoundError as exc:
        raise ConfigError(f"dataset build --kind cog: {exc}") from None
    card = read_dataset(path).card
    print(
        f"cog dataset: {card['samples']:,} samples (0.14 s) of {card['trials']} trials "
        f"{card['trials_per_kind']}, {card['slip_samples']:,} slip samples, train/val/test "
        f"trials {card['split']['trials']} -> {path}"
    )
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


_RUN_FOLDER = "a run folder with one yarpdatadumper folder per port (as `devrobot babble` writes)"


def cmd_dataset_build(args: argparse.Namespace) -> int:
    """Synchronize and preprocess the dumps of a run folder into a dataset folder."""
    from devrobot.data.preprocess import PreprocessConfig
    from devrobot.data.sync import MissingStreamsError
    from devrobot.io.dataset_files import DatasetExistsError
    from devrobot.io.dump_parts import PortMappingError
    from devrobot.pipeline.datasets import build_from_dumps

    source = Path(args.path)
    if not source.is_dir():
        what = "is not a folder" if source.exists() else "does not exist"
        raise ConfigError(f"dataset build: {source} {what}; expected {_RUN_FOLDER}")
    if args.kind == "grasp":
        return _dataset_build_grasp(args, source)
    if args.kind == "haptic":
        return _dataset_build_haptic(args, source)
    if args.kind == "cog":
        return _dataset_build_cog(args, source)
    if args.kind == "ecs":
        return _dataset_build_ecs(args, source)
    config = PreprocessConfig(
        normalization=args.normalization, mirror=not args.no_mirror,
        drop_duplicates=args.drop_duplicates, seed=args.seed, rows=args.rows,
        test_fraction=args.test_fraction, val_fraction=args.val_fraction,
    )  # fmt: skip
    try:
        result = build_from_dumps(
            source, args.out, method=args.sync, preprocess=config,
            mapping=_mapping(args.map), strict=args.strict, overwrite=args.overwrite,
        )  # fmt: skip
    except DatasetExistsError as exc:  # the library's words are Python's (overwrite=True)
        raise ConfigError(f"{exc.path} already exists; pass --overwrite to replace it") from None
    except MissingStreamsError as exc:
        raise ConfigError(
            f"{source}: no dump found for {exc.missing} among ports {exc.ports or 'none'}; "
            f"expected {_RUN_FOLDER}; if the port names differ, name each part's port with "
            f"--map PART=PORT (e.g. --map left_hand=/icub/skin/left_hand)"
        ) from None
    except PortMappingError as exc:
        raise ConfigError(f"--map: {exc}") from None
    print(result.line())
    return 0


def _dataset_build_grasp(args: argparse.Namespace, source: Path) -> int:
    """`dataset build --kind grasp`: one row per control step of grasp recordings."""
    from devrobot.data.grasp_dataset import GraspDatasetConfig
    from devrobot.io.dataset_files import DatasetExistsError
    from devrobot.pipeline.datasets import build_grasp_from_dumps

    config = GraspDatasetConfig(
        seed=args.seed, test_fraction=args.test_fraction, val_fraction=args.val_fraction
    )
    try:
        result = build_grasp_from_dumps(
            source, args.out, config=config, strict=args.strict, overwrite=args.overwrite
        )
    except DatasetExistsError as exc:
        raise ConfigError(f"{exc.path} already exists; pass --overwrite to replace it") from None
    except FileNotFoundError as exc:
        raise ConfigError(f"dataset build --kind grasp: {exc}") from None
    print(result.line())
    return 0


# --- haptic exploration (issue 12, Hands part 3: the Lucs Haptic Hand II) ----------------------
def _dataset_build_haptic(args: argparse.Namespace, source: Path) -> int:
    """`dataset build --kind haptic`: one row per completed grasp of haptic explorations."""
    from devrobot.io.dataset_files import DatasetExistsError
    from devrobot.pipeline.haptic import build_haptic

    try:
        result = build_haptic(source, Path(args.out), seed=args.seed,
                              test_fraction=args.test_fraction, val_fraction=args.val_fraction,
                              strict=args.strict, overwrite=args.overwrite)  # fmt: skip
    except DatasetExistsError as exc:
        raise ConfigError(f"{exc.path} already exists; pass --overwrite to replace it") from None
    except FileNotFoundError as exc:
        raise ConfigError(f"dataset build --kind haptic: {exc}") from None
    print(result.line())
    return 0


# --- Hands, part 2: the ECS dataset and `train ecs` (issue 11; devrobot.pipeline.ecs_training)
def _dataset_build_ecs(args: argparse.Namespace, source: Path) -> int:
    """`dataset build --kind ecs`: one 15x33 frame per labelled 150 Hz frame of ECS recordings."""
    from devrobot.io.dataset_files import DatasetExistsError
    from devrobot.pipeline.datasets import build_ecs_from_dumps

    try:
        result = build_ecs_from_dumps(source, Path(args.out), seed=args.seed,
                                      test_fraction=args.test_fraction,
                                      val_fraction=args.val_fraction, strict=args.strict,
                                      overwrite=args.overwrite)  # fmt: skip
    except DatasetExistsError as exc:
        raise ConfigError(f"{exc.path} already exists; pass --overwrite to replace it") from None
    except FileNotFoundError as exc:
        raise ConfigError(f"dataset build --kind ecs: {exc}") from None
    print(result.line())
    return 0


def _ecs_experiment(args: argparse.Namespace) -> int:
    from devrobot.config import ECSExperimentConfig
    from devrobot.pipeline.ecs_experiment import run_ecs_experiment, summary_line

    if args.seeds:
        raise ConfigError("--seeds: the ecs experiment has one seed (`seed` in its config)")
    config = load_config(args.config, ECSExperimentConfig)
    if args.workers is not None:
        config = replace(config, workers=args.workers)
    out = Path(args.out) if args.out else Path("runs") / config.name
    started = time.perf_counter()
    try:
        results = run_ecs_experiment(config, out, figures=not args.no_figures)
    except RuntimeError as exc:  # a stage's code is not installed (gtac's recorder)
        raise ConfigError(str(exc)) from None
    print(summary_line(results, out, time.perf_counter() - started))
    return 0


def cmd_train_ecs(args: argparse.Namespace) -> int:
    """Cross-validate one ECS classifier, fit it on all frames, save it (seed 003)."""
    from devrobot.pipeline.ecs_training import train_ecs

    result = train_ecs(args.dataset, args.out, model=args.model, swf=args.swf, folds=args.folds,
                       scheme=args.scheme, seed=args.seed, epochs=args.epochs,
                       lines=_stderr_lines(not args.no_progress))  # fmt: skip
    print(result.line())
    return 0


def _add_train_ecs(models: argparse._SubParsersAction) -> None:
    t = _command(models, "ecs", cmd_train_ecs,
                 "an ECS classifier of the GTac hand (seed 003: CNN or QDA)",
                 "Cross-validate the CNN of seed 003 (two 3x3 conv blocks, 2985 parameters with "
                 "SWF, 2121 without; Adam 0.001, batch 12) or QDA on an ECS dataset (devrobot "
                 "dataset build --kind ecs) with five shuffled folds (the paper's protocol) "
                 "and/or five folds grouped by stimulus trial (no trial in train and test), "
                 "then fit it on all frames. Writes the model (CNN: cnn.keras + cnn.npz, the "
                 "numpy weights of the live loop; QDA: qda.npz, no pickle), metrics.json and "
                 "confusion-<scheme>.png.",
                 parents=(_NO_PROGRESS,),
                 epilog="examples:\n  devrobot train ecs runs/ecs1-dataset --model cnn --swf "
                        "--folds 5 --out models/ecs-cnn\n  devrobot train ecs "
                        "runs/ecs1-dataset --model qda --folds 5 --out models/ecs-qda")  # fmt: skip
    t.add_argument("dataset", help="ECS dataset folder (devrobot dataset build --kind ecs)")
    t.add_argument("--model", choices=["cnn", "qda"], default="cnn", help="classifier")
    swf = t.add_mutually_exclusive_group()
    swf.add_argument("--swf", dest="swf", action="store_true", default=None,
                     help="15x33 frames with the sectionwise features (the CNN's default)")
    swf.add_argument("--no-swf", dest="swf", action="store_false",
                     help="15x19 frames without them (QDA's default)")  # fmt: skip
    t.add_argument("--folds", type=int, default=5, help="cross-validation folds")
    t.add_argument("--scheme", choices=["shuffled", "grouped", "both"], default="both",
                   help="shuffled frames (the paper), folds grouped by trial, or both")
    t.add_argument("--epochs", type=int, default=15, help="CNN epochs (the paper: 15)")
    t.add_argument("--seed", type=int, default=1, help="folds, weights, shuffles, dropout")
    t.add_argument("--out", required=True, help="model folder")


def cmd_haptic_explore(args: argparse.Namespace) -> int:
    """Record haptic explorations of the Lucs hand (seed 000), resumable."""
    from devrobot.config import LUCS_OBJECTS, HapticCommanderConfig, HapticSessionConfig
    from devrobot.pipeline.haptic import explore, explore_summary

    if args.all_objects == bool(args.object):
        raise ConfigError("haptic explore: give --object NAME (repeatable) or --all-objects")
    objects = list(LUCS_OBJECTS) if args.all_objects else list(args.object)
    config = HapticSessionConfig(commander=HapticCommanderConfig(grasps=args.grasps))
    started = time.perf_counter()
    runs = explore(objects, args.explorations, args.seed, Path(args.out), workers=args.workers,
                   progress=not args.no_progress, config=config)  # fmt: skip
    print(explore_summary(runs, time.perf_counter() - started))
    return 0


def _add_haptic(sub: argparse._SubParsersAction) -> None:
    from devrobot.config import LUCS_OBJECTS

    hp = _command(sub, "haptic", None, "the Lucs Haptic Hand II explores objects (seed 000)")
    action = _actions(hp, "action")
    ex = _command(
        action, "explore", cmd_haptic_explore, "record haptic explorations of objects",
        "Each exploration: the object clamped under the hand at a pose drawn from the seed, the "
        "Commander's grasps at 2 heights x 5 wrist angles (9 by default), each grasp by the "
        "Grasping Module (proximal segments close until their sensors' summed reading passes "
        "the threshold or they reach their limit, then each finger's distal segment), recorded "
        "as yarpdatadumper dumps of /lucsHand/pressure:o (45 sensors) and "
        "/lucsHand/motors/state:o (8 servo angles) with ground truth, one folder per "
        "exploration (OUT/<object>-<k>). Running it again on the same --out resumes it. "
        "`devrobot dataset build OUT --kind haptic` reads it.",
        parents=(_NO_PROGRESS,),
        epilog="examples:\n  devrobot haptic explore --object boccia --explorations 5 --seed 1 "
               "--out runs/haptic1\n  devrobot haptic explore --all-objects --explorations 5 "
               "--out runs/haptic-all",
    )  # fmt: skip
    ex.add_argument(
        "--object",
        action="append",
        help=f"object to explore (repeatable; Table 1: {', '.join(LUCS_OBJECTS)})",
    )
    ex.add_argument("--all-objects", action="store_true", help="the six objects of Table 1")
    ex.add_argument("--explorations", type=int, default=5, help="explorations per object")
    ex.add_argument("--seed", type=int, default=1, help="seed of the explorations")
    ex.add_argument("--out", required=True, help="output folder")
    ex.add_argument("--workers", type=int, default=1, help="processes recording explorations")
    ex.add_argument("--grasps", type=int, default=9, help="grasps per exploration (<= 10)")


# --- scale out (issue 13): --workers / --ray / --retries, babble --sessions, sweep -------------
def _add_scale_options(
    parser: argparse.ArgumentParser, *, workers: bool = True, sessions: bool = False,
    workers_default: str = "1, this process",
) -> None:  # fmt: skip
    from devrobot.scale.cli import add_executor_options

    if sessions:
        parser.add_argument(
            "--sessions", type=int, help="record N independent sessions under --out "
            "(session-000, ...; session k's seed is child k of --seed's SeedSequence)",
        )  # fmt: skip
    add_executor_options(parser, workers=workers, retries=sessions,
                         workers_default=workers_default)  # fmt: skip


def _ray_block(args: argparse.Namespace, workers: bool = False):
    """With --ray (or, `workers`, --workers N > 1), a block whose task maps run on that
    executor (devrobot.scale.using); else nothing."""
    if not getattr(args, "ray", None) and not (workers and (args.workers or 1) > 1):
        return nullcontext()
    from contextlib import ExitStack

    from devrobot.scale import using
    from devrobot.scale.cli import executor_for

    stack = ExitStack()
    count = (args.workers or 1) if workers else 1
    stack.enter_context(using(stack.enter_context(executor_for(args, workers=count))))
    return stack


def cmd_sweep(args: argparse.Namespace) -> int:
    """Grid or random search over pipeline parameters, scored on the validation split."""
    from devrobot.scale.cli import executor_for, progress_of
    from devrobot.scale.sweep import load_sweep, run_sweep

    sweep = load_sweep(args.config)
    out = Path(args.out) if args.out else Path("runs") / sweep.name
    with executor_for(args) as executor:
        result = run_sweep(sweep, out, executor, retries=args.retries,
                           progress=progress_of(args))  # fmt: skip
    print(result.line())
    return 0 if not result.run.failed else 1


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    sw = _command(
        sub, "sweep", cmd_sweep, "grid / random search over any stage's parameters",
        "Train and score the self-touch models at every point of a grid or of random draws "
        "over parameters of any stage (dotted SelfTouchConfig keys: session.*, som.*, "
        "mrfsom.*, bal.*, filter.*), each point a task (--workers / --ray), scored on the "
        "validation split only (the test split is never read). Writes sweep.parquet (one row "
        "per point), sweep.png (best point highlighted), best.json and the manifest; running "
        "it again skips the finished points.",
        parents=(_NO_PROGRESS,),
        epilog="examples:\n  devrobot sweep experiments/bal_sweep.toml --workers 2\n"
        "  devrobot sweep experiments/bal_sweep.toml --ray auto",
    )  # fmt: skip
    sw.add_argument("config", help="sweep TOML (experiments/bal_sweep.toml)")
    sw.add_argument("--out", help="output folder (default: runs/<sweep name>)")
    from devrobot.scale.cli import add_executor_options

    add_executor_options(sw)


# --- dataset regenerate (issue 9): datasets/<name>.toml recipes, checked against their lock ---
def cmd_dataset_regenerate(args: argparse.Namespace) -> int:
    """Re-run a dataset recipe and check the result against its lock (exit 1, naming every
    difference, if it differs), or (re)write the lock with --write-lock."""
    from devrobot.pipeline.recipes import LockMismatchError, run_recipe

    try:
        with _ray_block(args, workers=True):
            run = run_recipe(args.path, args.out, write_lock=args.write_lock,
                             bars=sys.stderr.isatty() and not (args.workers or 1) > 1)  # fmt: skip
    except LockMismatchError as exc:
        print(f"devrobot: error: {exc}", file=sys.stderr)
        return 1
    print(run.line())
    return 0


def cmd_dataset_info(args: argparse.Namespace) -> int:
    """Print the dataset card."""
    from devrobot.data.dataset import dataset_info

    print(dataset_info(args.path))
    return 0


def cmd_dataset_export(args: argparse.Namespace) -> int:
    """Write the dataset in the thesis' JSON layout."""
    from devrobot.pipeline.datasets import export_thesis_json

    out = Path(args.out) if args.out else Path(args.path) / "thesis.json"
    path = export_thesis_json(args.path, out)
    print(f"export: thesis-json -> {path}")
    return 0


def _validate_out(dataset_dir: Path, out: str | None) -> Path:
    """The replay's output folder: `out`, default runs/validate-<dataset name>; never inside
    the dataset (a dataset folder holds what its build wrote, nothing else)."""
    folder = Path(out) if out else Path("runs") / f"validate-{dataset_dir.resolve().name}"
    if folder.resolve().is_relative_to(dataset_dir.resolve()):
        raise ConfigError(
            f"--out {folder} is inside the dataset {dataset_dir}; validation output goes to "
            f"another folder (default runs/validate-<dataset name>)"
        )
    return folder


def cmd_dataset_validate(args: argparse.Namespace) -> int:
    """Check schema and card; with --replay re-feel the labels in simulation and give a
    verdict (exit 1 when the replay check fails)."""
    from devrobot.io.dataset_files import read_dataset

    dataset_dir = Path(args.path)
    dataset = read_dataset(dataset_dir)
    print(f"{dataset_dir}: schema and card consistent, {len(dataset):,} samples")
    if not args.replay:
        return 0
    out = _validate_out(dataset_dir, args.out)
    import numpy as np

    from devrobot.io.atomic import atomic_write_json, atomic_write_text
    from devrobot.sim.replay import replay_labels

    rows = np.arange(len(dataset))
    if args.limit and args.limit < len(rows):
        rows = np.sort(np.random.default_rng(0).choice(rows, size=args.limit, replace=False))
    chips = np.hstack([dataset.chips(p) for p in SKIN_PARTS])[rows]
    result = replay_labels(dataset.joints[rows], chips, rows=rows)
    touch_tolerance, part_tolerance = args.max_touch / 100.0, args.max_parts / 100.0
    passed = result.passes(touch_tolerance, part_tolerance)
    worst = result.worst(args.worst)
    lines = ["row,time,label_touch,replay_touch,chips_disagreeing"]
    for k in worst:
        row = int(result.rows[k])
        lines.append(
            f"{row},{dataset.frame['time'].iat[row]:.6f},{int(result.label_touch[k])},"
            f"{int(result.replay_touch[k])},{int(result.chip_disagreements[k])}"
        )
    out.mkdir(parents=True, exist_ok=True)
    worst_csv = atomic_write_text(out / "replay_worst.csv", "\n".join(lines) + "\n")
    atomic_write_json(out / "replay.json", {
        "dataset": str(dataset_dir.resolve()), "samples": int(len(rows)), "limit": args.limit,
        "passed": passed,
        "touch_disagreement_rate": result.touch_disagreement_rate,
        "part_disagreement_rate": result.part_disagreement_rate,
        "chip_disagreement_rate": result.chip_disagreement_rate,
        "touch_tolerance": touch_tolerance, "part_tolerance": part_tolerance,
    })  # fmt: skip
    print(
        f"replay: {len(rows):,} samples; worst {len(worst)} -> {worst_csv}, {out / 'replay.json'}"
    )
    print(result.verdict(touch_tolerance, part_tolerance))
    return 0 if passed else 1


# ----------------------------------------------------------------------------------------------
# The parser: one sub-parser per command and per action, each with only its own options
# ----------------------------------------------------------------------------------------------


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Prose wrapped to the terminal, example blocks (lines indented by two spaces) as
    written; an option's default after its help (none for flags and for options whose default
    is unset: their help says where the value comes from)."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        blocks = []
        for block in text.split("\n\n"):
            if "\n  " in block or block.startswith("  "):
                blocks.append(textwrap.indent(block, indent))
            else:
                prose = " ".join(block.split())
                blocks.append(
                    textwrap.fill(
                        prose, width, initial_indent=indent, subsequent_indent=indent,
                        break_on_hyphens=False,
                    )
                )  # fmt: skip
        return "\n\n".join(blocks)

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or not action.help:
            return action.help
        return super()._get_help_string(action)


def _command(
    sub: argparse._SubParsersAction,
    name: str,
    func: Callable[[argparse.Namespace], int] | None,
    summary: str,
    description: str = "",
    *,
    parents: tuple[argparse.ArgumentParser, ...] = (),
    progress: tuple[str, str] | None = None,
    epilog: str | None = None,
) -> argparse.ArgumentParser:
    """Add the sub-command `name` that runs `func` (None: a command with actions below it);
    `summary` is its line in the parent's help, `description` its own help text;
    `progress=(label, unit)` shows a bar for the long loops it runs (see `devrobot.progress`)
    unless --no-progress."""
    parser = sub.add_parser(
        name, help=summary, description=description or f"{summary[0].upper()}{summary[1:]}.",
        epilog=epilog, parents=list(parents), formatter_class=_HelpFormatter,
    )  # fmt: skip
    if func is not None:
        parser.set_defaults(func=func, progress_bar=progress)
    return parser


def _actions(parser: argparse.ArgumentParser, dest: str) -> argparse._SubParsersAction:
    return parser.add_subparsers(dest=dest, required=True, metavar=dest.upper())


def _flag_parser(*flags: tuple[str, str]) -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    for flag, text in flags:
        parent.add_argument(flag, action="store_true", help=text)
    return parent


_NO_PROGRESS = _flag_parser(("--no-progress", "no progress bars or lines on stderr"))
_CHAINS = [f"{side}_{kind}" for side in SIDES for kind in CHAIN_JOINTS]
_MRF_REGIONS = {"forearm": "quadrants", "hand": "fingers_palm"}  # = pipeline.selftouch's


def _add_babble(sub: argparse._SubParsersAction) -> None:
    c = SessionConfig()
    b = _command(
        sub, "babble", cmd_babble, "run a babbling session that records yarpdatadumper dumps",
        "Run a motor babbling session of the simulated torso and record every port as a "
        "yarpdatadumper dump (one folder per port), with a ground-truth sidecar, config.json "
        "and checkpoints. Options override the --config file; an option left out keeps the "
        "file's value, or the default shown.",
        parents=(_NO_PROGRESS,),
        epilog="examples:\n  devrobot babble --duration 600 --seed 1 --out runs/babble1\n"
        "  devrobot babble --resume runs/babble1 --duration 1200   # extend a finished session",
    )  # fmt: skip
    b.add_argument("--out", help="output folder (one yarpdatadumper folder per port inside)")
    b.add_argument("--resume", metavar="DIR",
                   help="continue a killed session, or extend a finished one with a longer "
                   "--duration / --samples")  # fmt: skip
    b.add_argument("--config", help="TOML file with SessionConfig tables ([skin], [babbling], ...)")
    b.add_argument("--mode", choices=["random", "sinusoidal", "kinematic"],
                   help=f"babbling controller (default: {c.mode})")  # fmt: skip
    b.add_argument(
        "--duration",
        type=float,
        help=f"simulated seconds, random and sinusoidal (default: {c.duration:g})",
    )
    b.add_argument("--samples", type=int,
                   help=f"configurations, kinematic (default: {c.samples})")  # fmt: skip
    b.add_argument("--seed", type=int, help=f"seed of every random stream (default: {c.seed})")
    b.add_argument("--arm", choices=["left", "right", "both", "alternate"],
                   help=f"arms that babble (default: {c.babbling.arms}; sinusoidal: left or "
                   f"right, default {c.sinusoidal.arm})")  # fmt: skip
    b.add_argument(
        "--part",
        choices=["arm", "hand"],
        help=f"sinusoidal: joints 0-6 or 7-15 (default: {c.sinusoidal.part})",
    )
    b.add_argument("--skin-mode", choices=["pressure", "icubsim"],
                   help=f"pressure: force spread over taxels; icubsim: a touched chip reads 255 "
                   f"(default: {c.skin.mode})")  # fmt: skip
    b.add_argument(
        "--hand-joints",
        choices=["all", "spread", "none"],
        help=f"articulated finger links (default: {c.torso.hand_joints})",
    )
    b.add_argument("--stamp", choices=["tx", "rx", "tx+rx"],
                   help=f"data.log time stamps (default: {c.ports.stamp})")  # fmt: skip
    b.add_argument("--gui", action="store_true", help="show the PyBullet window (real time)")
    _add_scale_options(b, sessions=True)


def _add_dataset(sub: argparse._SubParsersAction) -> None:
    ds = _command(sub, "dataset", None, "build, describe, validate, export or regenerate a dataset",
                  "Datasets: synchronized, preprocessed samples (joints + skin chips + labels) "
                  "built from the dumps of a run folder.")  # fmt: skip
    actions = _actions(ds, "action")

    b = _command(
        actions, "build", cmd_dataset_build, "build a dataset from the dumps of a run folder",
        "Read the yarpdatadumper folders of a run (found by the port name in each info.log; "
        "/icub/... and /icubSim/... both work), synchronize and preprocess them, measure the "
        "mislabel rate against the ground-truth sidecar when there is one, and write "
        "data.parquet, card.json / card.md, build.json and schema_version.",
        epilog="example:\n  devrobot dataset build runs/babble1 --out datasets/selftouch-v1",
    )  # fmt: skip
    b.add_argument("path", help="run folder with one yarpdatadumper folder per port")
    b.add_argument("--out", required=True, help="dataset folder to write")
    b.add_argument(
        "--kind",
        choices=["selftouch", "grasp", "haptic", "cog", "ecs"],
        default="selftouch",
        help="selftouch: babbling dumps (default); grasp: grasp-session recordings (a run or a "
        "folder of runs), one row per control step, split by session (--seed, --test-fraction, "
        "--val-fraction, --strict, --overwrite apply; the other options are self-touch's); "
        "haptic: Lucs-hand explorations (`devrobot haptic explore`), one row per completed "
        "grasp, split by exploration (the same options apply); "
        "cog: Cog's hand's recordings (`devrobot cog hardness|slip`), one row per 0.14 s "
        "sample, split by whole trials; "
        "ecs: GTac-hand stimulus recordings (`devrobot ecs record`), one 15x33 frame per "
        "150 Hz frame inside a stimulus trial (Algorithm 1 + SWF), split by whole trials",
    )
    b.add_argument(
        "--sync",
        choices=["interpolate", "thesis"],
        default="interpolate",
        help="interpolate: joints at each skin sample; thesis: 3-decimal merge",
    )
    b.add_argument("--normalization", choices=["thesis", "icubsim"], default="thesis",
                   help="joint ranges the normalized columns use")  # fmt: skip
    b.add_argument("--no-mirror", action="store_true", help="do not add left/right mirrors")
    b.add_argument("--drop-duplicates", action="store_true", help="drop repeated samples")
    b.add_argument("--seed", type=int, default=0, help="train/val/test split seed")
    b.add_argument(
        "--rows",
        choices=["settled", "all"],
        default="settled",
        help="one row per babbling move (its settled pose) or every skin sample",
    )
    b.add_argument("--test-fraction", type=float, default=0.2,
                   help="share of the moves held out for test")  # fmt: skip
    b.add_argument("--val-fraction", type=float, default=0.2,
                   help="share of the remaining moves held out for val")  # fmt: skip
    b.add_argument(
        "--map",
        action="append",
        metavar="PART=PORT",
        help="explicit port of a part, repeatable (e.g. left_hand=/icub/skin/left_hand)",
    )
    b.add_argument("--strict", action="store_true", help="any bad dump line is an error")
    b.add_argument("--overwrite", action="store_true", help="replace an existing --out")

    i = _command(actions, "info", cmd_dataset_info, "print a dataset's card")
    i.add_argument("path", help="dataset folder")

    from devrobot.sim.replay import PART_TOLERANCE, TOUCH_TOLERANCE  # no pybullet at import

    v = _command(
        actions, "validate", cmd_dataset_validate, "check a dataset; --replay re-feels its labels",
        "Check the schema and the card. With --replay, put the simulated robot into each "
        "sample's joint configuration (kinematic, no dynamics) and compare the skin it feels "
        "with the sample's labels. The dataset passes when the replay contradicts the touch "
        "label of at most --max-touch % of the samples and the touched parts of at most "
        "--max-parts %; exit code 1 when it fails. Chips that differ while the parts agree "
        "are the pressure footprint the force-free replay does not feel, not label errors. "
        "The offenders (replay_worst.csv) and the rates (replay.json) go to --out, never "
        "into the dataset.",
        parents=(_NO_PROGRESS,), progress=("replay", "sample"),
    )  # fmt: skip
    v.add_argument("path", help="dataset folder")
    v.add_argument("--replay", action="store_true", help="re-check the labels in simulation")
    v.add_argument("--limit", type=int, help="replay at most this many samples (drawn at random)")
    v.add_argument("--worst", type=int, default=20, help="offenders written to replay_worst.csv")
    v.add_argument("--out", help="output folder (default: runs/validate-<dataset name>)")
    v.add_argument("--max-touch", type=float, default=100 * TOUCH_TOLERANCE, metavar="PERCENT",
                   help="pass: touch / no-touch disagreement at most this share")  # fmt: skip
    v.add_argument("--max-parts", type=float, default=100 * PART_TOLERANCE, metavar="PERCENT",
                   help="pass: touched-part disagreement at most this share")  # fmt: skip

    g = _command(
        actions, "regenerate", cmd_dataset_regenerate, "re-run a dataset recipe, check its lock",
        "Re-run the babbling and build of a dataset recipe (datasets/NAME.toml) into --out (a "
        "killed run resumes) and check the result against datasets/NAME.lock.json: exit code 1, "
        "naming every difference, when it differs. --write-lock (re)writes the lock instead.",
    )  # fmt: skip
    g.add_argument("path", metavar="RECIPE", help="dataset recipe (datasets/NAME.toml)")
    g.add_argument("--out", help="output folder (default: runs/datasets/NAME)")
    g.add_argument("--write-lock", action="store_true", help="(re)write the lock, do not check")
    _add_scale_options(g, workers_default="1: the seeds one after the other")

    e = _command(actions, "export", cmd_dataset_export, "write a dataset in another format",
                 "Write the dataset in the thesis' JSON layout (both arms' joints with the 32 "
                 "compressed chip values of the four skin parts per sample).")  # fmt: skip
    e.add_argument("path", help="dataset folder")
    e.add_argument("--format", choices=["thesis-json"], default="thesis-json",
                   help="output format")  # fmt: skip
    e.add_argument("--out", help="output file (default: PATH/thesis.json)")


def _add_train(sub: argparse._SubParsersAction) -> None:
    t = _command(sub, "train", None, "train one self-touch model (SOM, MRF-SOM, BAL, filter)",
                 "Train the models of one stage of the self-touch pipeline with the experiment's "
                 "settings (devrobot.config.SelfTouchConfig, or --config), overridden by the "
                 "options given, and write them (NPZ + JSON header; the filter: .keras + JSON "
                 "sidecar). The same --seed as an experiment trains the same models.")  # fmt: skip
    models = _actions(t, "model")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", help="SelfTouchConfig TOML (default: the built-in defaults, "
                        "which experiments/selftouch.toml uses)")  # fmt: skip
    common.add_argument(
        "--seed",
        type=int,
        default=1,
        help="run seed (the experiment's seed S trains the same models)",
    )
    common.add_argument("--out", required=True,
                        help="model file (.npz; filter: .keras; the suffix is added), or a "
                        "folder when the stage writes several models")  # fmt: skip
    parents = (common, _NO_PROGRESS)
    defaults = SelfTouchConfig()
    som, mrf, bal, flt = defaults.som, defaults.mrfsom, defaults.bal, defaults.filter

    def grid_help(settings: Any) -> str:
        forearm, hand = ("x".join(map(str, g)) for g in (settings.forearm_grid, settings.hand_grid))
        return f"map size (default: {forearm} forearm, {hand} hand)"

    def unset(parser: argparse.ArgumentParser, *names: str) -> None:
        """Options the other stages have: unset here (`cmd_train` reads every one)."""
        parser.set_defaults(**dict.fromkeys(names))

    s = _command(models, "som", cmd_train, "the SOMs of the arm chains' joints",
                 "Fit the self-organizing map of each chain (forearm = joints 0-4 of an arm, "
                 "hand = joints 5-15) on the dataset's training rows.",
                 parents=parents)  # fmt: skip
    s.add_argument("dataset", help="dataset folder")
    s.add_argument("--part", choices=[*_CHAINS, "all"], help="one chain (default: all four)")
    s.add_argument("--grid", metavar="ROWSxCOLS", help=grid_help(som))
    s.add_argument("--topology", choices=["rectangular", "hexagonal"],
                   help=f"grid topology (default: {som.topology})")  # fmt: skip
    s.add_argument("--algorithm", choices=["online", "batch"],
                   help=f"training rule (default: {som.algorithm})")  # fmt: skip
    s.add_argument("--epochs", type=int, help=f"training epochs (default: {som.epochs})")
    unset(s, "touched", "models")

    m = _command(models, "mrfsom", cmd_train, "the MRF-SOMs of the skin kinds' touches",
                 "Fit the MRF-SOM of the forearm and / or the hand skin on every synthetic touch "
                 "of the configured patch sizes (no dataset needed).",
                 parents=parents, progress=("train mrfsom", "epoch"))  # fmt: skip
    m.add_argument("--part", choices=[*_MRF_REGIONS, "all"], help="one skin kind (default: both)")
    m.add_argument("--grid", metavar="ROWSxCOLS", help=grid_help(mrf))
    m.add_argument("--mask", choices=sorted(set(_MRF_REGIONS.values())),
                   help="regions; must be the part's own (forearm: quadrants, hand: "
                   "fingers_palm)")  # fmt: skip
    m.add_argument("--epochs", type=int, help=f"training epochs (default: {mrf.epochs})")
    unset(m, "dataset", "touched", "models")

    a = _command(models, "bal", cmd_train, "the BAL associators of the touched skin parts",
                 "Fit the bidirectional associator from the four SOM codes to a skin part's "
                 "touch code on the training rows with a touch; needs the SOMs and MRF-SOMs in "
                 "--models.",
                 parents=parents, progress=("train bal", "epoch"))  # fmt: skip
    a.add_argument("dataset", help="dataset folder")
    a.add_argument("--touched", "--part", choices=[*SKIN_PARTS, "all"], dest="touched",
                   metavar="PART",
                   help="the touched skin part it predicts (default: all four)")  # fmt: skip
    a.add_argument("--hidden", type=int, help=f"hidden units (default: {bal.hidden})")
    a.add_argument("--epochs", type=int, help=f"training epochs (default: {bal.epochs})")
    a.add_argument("--models", help="folder with the SOMs and MRF-SOMs (default: --out's folder)")
    unset(a, "part", "grid")

    f = _command(models, "filter", cmd_train, "the touch / no-touch filter (Keras MLP)",
                 "Fit the touch filter, a Keras MLP on both arms' joints, on every training row.",
                 parents=parents, progress=("train filter", "epoch"))  # fmt: skip
    f.add_argument("dataset", help="dataset folder")
    f.add_argument("--epochs", type=int, help=f"training epochs (default: {flt.epochs})")
    unset(f, "part", "touched", "grid", "models")
    _add_train_tmpsom(models)
    _add_train_ecs(models)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="devrobot", description=DESCRIPTION, formatter_class=_HelpFormatter,
        epilog=f"examples:\n{EXAMPLES}\n\n`devrobot COMMAND --help` shows a command's options "
        "and defaults.",
    )  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_babble(sub)

    r = _command(sub, "report", cmd_report, "write report.md with figures for a run folder",
                 "Write report.md, its PNG figures and report.json for one babbling run folder "
                 "(finished or partly written): ports, touch statistics, skin touch map, joint "
                 "trajectories, touch timeline, renders.")  # fmt: skip
    r.add_argument("run", help="run folder (as `devrobot babble --out` writes it)")
    r.add_argument("--out", help="report folder (default: RUN/report)")

    d = _command(
        sub, "demo", cmd_demo, "main job: babbling session -> dataset -> every model -> report",
        "The main job on defaults: one seed of the self-touch experiment with fewer babbling "
        "moves: kinematic self-touch babbling, its dataset, every model of the pipeline trained "
        "with the experiment's settings (devrobot.config.SelfTouchConfig) and evaluated, and a "
        "report (OUT/report.md, OUT/results.json). Running it again on the same --out resumes "
        "it.",
        parents=(_NO_PROGRESS,),
    )  # fmt: skip
    d.add_argument("--out", default="runs/demo", help="output folder")
    d.add_argument("--samples", type=int, default=4000,
                   help="kinematic babbling moves (settled poses) of the one seed")  # fmt: skip
    d.add_argument("--check-duration", type=float,
                   help="simulated s of dynamic babbling that check the labels (0: none; "
                   "default: the experiment's)")  # fmt: skip
    d.add_argument("--seed", type=int, default=1, help="seed of the session and the models")

    _add_dataset(sub)
    _add_train(sub)
    _add_sweep(sub)

    ev = _command(sub, "evaluate", None, "score trained models on a dataset, with figures")
    what = _actions(ev, "what")
    s = _command(what, "selftouch", cmd_evaluate, "score the self-touch models on a dataset",
                 "Score a folder of self-touch models on a dataset: results.json (flat stable "
                 "keys), report.md with tables and figures.")  # fmt: skip
    s.add_argument("dataset", help="dataset folder")
    s.add_argument("--models", required=True, help="folder with every model file")
    s.add_argument("--out", required=True, help="report folder")
    s.add_argument("--no-renders", action="store_true", help="skip the PyBullet renders")
    s.add_argument("--config", help="SelfTouchConfig TOML (default: the built-in defaults)")
    s.add_argument(
        "--readout", choices=["winner", "threshold"],
        help=f"BAL output rule (default: the config's, {SelfTouchConfig().bal.readout}); "
        "threshold = the thesis' (every unit above 0.4)",
    )  # fmt: skip

    ex = _command(sub, "experiment", None, "run an experiment config end to end")
    action = _actions(ex, "action")
    x = _command(action, "run", cmd_experiment, "run every seed of an experiment config",
                 "Babble, build the dataset, train and evaluate every model for each seed of "
                 "the config, aggregate mean / std into results.json and write report.md. A "
                 "killed run resumes where it stopped when started again.")  # fmt: skip
    x.add_argument("config", help="TOML file (experiments/selftouch.toml, "
                   "experiments/grasp_ligand.toml, experiments/haptic_tmpsom.toml, "
                   "experiments/cog_hand.toml)")  # fmt: skip
    x.add_argument("--out", help="output folder (default: runs/<config name>)")
    x.add_argument("--seeds", help="comma-separated seeds replacing the config's")
    x.add_argument("--no-figures", action="store_true", help="results.json only, no report")
    _add_scale_options(x, workers_default="the config's `workers`")

    gr = _command(sub, "grasp", None, "the tendon hand learns to grasp (seed 004)")
    action = _actions(gr, "action")
    le = _command(action, "learn", cmd_grasp_learn, "one learning run, recorded",
                  "One learning run (seed 004, Fig. 4 / Fig. 8): fingers extended, the object "
                  "put on the palm, exploration, grasp, the holding test (palm tilted 30 deg "
                  "for 2 s), the object taken away, the hand re-opening. Recorded like every "
                  "session (yarpdatadumper dumps of /tendonHand/bend:o, pressure:o, "
                  "motors/state:o, ground truth, checkpoints: a killed run resumes when the "
                  "command is run again); learning.json holds the numbers, per-cycle records "
                  "and weight snapshots. `devrobot dataset build OUT --kind grasp` reads it.",
                  parents=(_NO_PROGRESS,))  # fmt: skip
    le.add_argument("--out", required=True, help="output folder")
    le.add_argument(
        "--object",
        default="sphere-60",
        help="object name (devrobot.sim.objects: sphere-60, cylinder-50, ...)",
    )
    le.add_argument("--seed", type=int, default=1, help="run seed (network, sensor noise)")
    le.add_argument("--cycles", type=int, help="learning cycles of 0.08 s (default: 300)")
    le.add_argument("--hand", choices=["tendon13"], help="the hand (default: the config's)")
    le.add_argument("--genome", help="an evolved specification (best.json of grasp evolve)")
    le.add_argument(
        "--no-learning",
        action="store_true",
        help="weights frozen: exploration alone (the before-learning baseline)",
    )
    le.add_argument("--gui", action="store_true", help="watch it in the PyBullet window")
    le.add_argument("--config", help="GraspExperimentConfig TOML (default: built-in)")
    ev = _command(action, "evolve", cmd_grasp_evolve,
                  "evolve the network specification (CMA-ES)",
                  "Artificial evolution of the ligand-receptor network specification: each "
                  "generation's specifications learn to grasp the fitness objects (settings of "
                  "--config, default the built-in experiments/grasp_ligand.toml); checkpointed "
                  "every generation, resumed by running the same command again. Writes "
                  "best.json, curve.json, checkpoint.json.", parents=(_NO_PROGRESS,))  # fmt: skip
    ev.add_argument("--out", required=True, help="output folder")
    ev.add_argument("--generations", type=int, help="default: the config's (30)")
    ev.add_argument("--population", type=int, help="default: the config's (24)")
    ev.add_argument("--seed", type=int, help="evolution seed (default: the config's)")
    ev.add_argument("--workers", type=int, help="processes evaluating a generation")
    ev.add_argument("--genes", choices=["parameters", "structure", "all"],
                    help="which genes evolve (default: the config's)")  # fmt: skip
    ev.add_argument("--config", help="GraspExperimentConfig TOML (default: built-in)")
    _add_scale_options(ev, workers=False)

    be = _command(sub, "bench", None, "measure the performance figures")
    what = _actions(be, "what")
    flags = _flag_parser(("--json", "machine-readable output"),
                         ("--quick", "smaller sizes (seconds, not a minute)"))  # fmt: skip
    _command(what, "sim", cmd_bench, "simulator speed (real-time factor)", parents=(flags,))
    _command(what, "parse", cmd_bench, "dump parsing speed (MB/s)", parents=(flags,))
    _command(what, "som", cmd_bench, "SOMs against minisom / somoclu", parents=(flags,))
    _command(what, "hand", cmd_bench, "tendon hand real-time factor", parents=(flags,))
    _command(what, "haptic", cmd_bench, "Lucs hand exploration real-time factor",
             parents=(flags,))  # fmt: skip
    _add_haptic(sub)
    _command(what, "cog", cmd_bench, "Cog's hand real-time factor", parents=(flags,))
    _add_cog(sub)
    _add_cog_learners(sub)  # after the hand's `cog` group, which it joins
    _command(what, "ecs", cmd_bench_ecs, "GTac hand: ECS recording real-time factor, CNN "
             "single-frame inference", parents=(flags,))  # fmt: skip
    _add_ecs(sub)
    _add_ecs_live(sub)  # after `ecs record`, whose `ecs` group it joins
    return parser


# --- Hands, part 2: the GTac-like hand's ECS recordings (issue 11; seed 003) -------------------
def cmd_ecs_record(args: argparse.Namespace) -> int:
    """Record ECS sessions of the GTac hand (one per grasp gesture), resumable."""
    from devrobot.pipeline.ecs_record import timed_record

    try:
        _, line = timed_record(Path(args.out), gestures=args.gestures,
                               samples_per_class=args.samples_per_class, seed=args.seed,
                               workers=args.workers, progress=not args.no_progress)  # fmt: skip
    except ValueError as exc:
        raise ConfigError(f"ecs record: {exc}") from None
    print(line)
    return 0


def cmd_bench_ecs(args: argparse.Namespace) -> int:
    from devrobot.bench.ecs import format_ecs_bench, run_ecs_bench

    result = run_ecs_bench(quick=args.quick)
    print(json.dumps(result, indent=2, sort_keys=True) if args.json else format_ecs_bench(result))
    return 0


def _add_ecs(sub: argparse._SubParsersAction) -> argparse._SubParsersAction:
    """`devrobot ecs ...`: the GTac hand's extrinsic-contact-state recordings. Returns the
    actions subparser (the live loops' commands join it)."""
    group = _command(sub, "ecs", None, "the GTac-like hand: extrinsic contact states (seed 003)")
    actions = _actions(group, "action")
    rec = _command(
        actions, "record", cmd_ecs_record, "record the 9 ECS stimuli on the grasped bar",
        "One session per grasp gesture (OUT/gesture-<g>): 2 s of the open hand (Algorithm 1's "
        "baseline), the closed-loop grasp of eq. 6 on the bar (102 mm, r 40 mm, 26.2 g), 1 s of "
        "settling once the fixture lets go, then stimulus trials at the top of the bar (forward, "
        "backward, left, right, none, pull, push, twist cw / ccw; randomized magnitude, onset, "
        "hold, release; rests between), --samples-per-class frames of each class. Dumps: "
        "/gtacHand/skin:o (285 raw counts at 150 Hz) and /gtacHand/motors_state:o (6 motors), "
        "ground truth with the applied wrench and trial labels. Running it again on the same "
        "--out resumes it. `devrobot dataset build OUT --kind ecs` reads it.",
        parents=(_NO_PROGRESS,),
        epilog="example:\n  devrobot ecs record --gestures 4 --samples-per-class 6500 --seed 1 "
               "--out runs/ecs1 --workers 2",
    )  # fmt: skip
    rec.add_argument("--gestures", type=int, default=4, help="grasp gestures 0..G-1 (<= 4)")
    rec.add_argument("--samples-per-class", type=int, default=6500,
                     help="trial frames per class and gesture (the paper: 6500)")  # fmt: skip
    rec.add_argument("--seed", type=int, default=1, help="seed of the recording")
    rec.add_argument("--out", required=True, help="output folder")
    rec.add_argument("--workers", type=int, default=1, help="processes recording sessions")
    return actions


# --- ECS live loops (issue 11, Hands part 2: ecs-live): devrobot ecs handover | ballhit ---------
def cmd_ecs_live(args: argparse.Namespace) -> int:
    """The 4-phase loop live with the trained CNN: egg handover or ball-hit recognition."""
    from devrobot.pipeline import ecs_live

    for flag, value in (("--trials", args.trials), ("--workers", args.workers)):
        _positive(value, flag)
    progress = not args.no_progress
    if args.action == "handover":
        options = ecs_live.HandoverOptions(object=args.object, gesture=args.gesture,
                                           baseline=args.baseline)  # fmt: skip
        result = ecs_live.run_handover(args.model, trials=args.trials, seed=args.seed,
                                       workers=args.workers, progress=progress,
                                       options=options)  # fmt: skip
        line = ecs_live.handover_summary(result)
    else:
        _positive(args.hits, "--hits")
        options = ecs_live.BallhitOptions(gesture=args.gesture, baseline=args.baseline)
        result = ecs_live.run_ballhit(args.model, trials=args.trials, hits_per_trial=args.hits,
                                      seed=args.seed, workers=args.workers, progress=progress,
                                      options=options)  # fmt: skip
        line = ecs_live.ballhit_summary(result)
    if args.out:
        line += f" -> {ecs_live.write_live_result(result, args.out)}"
    print(line)
    return 0


def _add_ecs_live(sub: argparse._SubParsersAction) -> None:
    """`devrobot ecs handover|ballhit` (joins the `ecs` group of `ecs record` if it is there)."""
    group = sub.choices.get("ecs")
    if group is None:
        group = _command(sub, "ecs", None, "the GTac-like hand's ECS (seed 003)")
        actions = _actions(group, "action")
    else:
        actions = next(a for a in group._actions if isinstance(a, argparse._SubParsersAction))
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--model", required=True, help="the trained CNN: a `devrobot train ecs "
                        "--model cnn` folder (its cnn.npz / model.npz / one .npz) or the .npz")
    common.add_argument("--seed", type=int, default=1, help="seed of the trials")
    common.add_argument("--workers", type=int, default=1, help="trials in parallel processes")
    common.add_argument("--gesture", type=int, help="grasp gesture (default: the task's own)")
    common.add_argument("--baseline", choices=("held", "open"),
                        help="Algorithm 1's baseline: the settled grasp (held) or the open hand "
                        "(open); default: the model file's")  # fmt: skip
    common.add_argument("--out", help="write <task>.json and figures/ here")
    ho = _command(actions, "handover", cmd_ecs_live, "hand an egg over to a person, live",
                  "Each trial: rest, the closed-loop grasp (eq. 6) of the egg, pre-ECS "
                  "baseline, then the CNN identifies the ECS every 150 Hz cycle while a "
                  "person (a kinematic holder: random delay, direction, speed) takes the egg; "
                  "the hand opens when pull or push persists 10 cycles after 'none'. Success: "
                  "released, the egg in the holder, never dropped, peak grasp force under the "
                  "crush limit.", parents=(common, _NO_PROGRESS),
                  epilog="example:\n  devrobot ecs handover --model models/ecs-cnn --object egg "
                         "--trials 20")  # fmt: skip
    ho.add_argument("--object", default="egg", help="object handed over (default: egg)")
    ho.add_argument("--trials", type=int, default=20, help="handovers")
    bh = _command(actions, "ballhit", cmd_ecs_live, "recognize shuttle hits on a held racket",
                  "Each trial: the racket (43 mm handle) grasped, pre-ECS baseline, then "
                  "--hits shuttle releases (5.2 g, 0.52 m pendulum from 45 deg) on the left or "
                  "right half of the head in shuffled order; the first ECS after 'none' names "
                  "the hit (twist CW -> left, CCW -> right), 1 s ignored after each.",
                  parents=(common, _NO_PROGRESS),
                  epilog="example:\n  devrobot ecs ballhit --model models/ecs-cnn --trials 6"
                  )  # fmt: skip
    bh.add_argument("--trials", type=int, default=6, help="trials")
    bh.add_argument("--hits", type=int, default=10, help="hits per trial")


def _add_cog(sub: argparse._SubParsersAction) -> argparse._SubParsersAction:
    """`devrobot cog ...` (Hands, part 4): Cog's hand's recorded trials. Returns the actions
    subparser (the learners' commands join it)."""
    cg = _command(sub, "cog", None, "Cog's hand: hardness curls, slips (seed 002)")
    action = _actions(cg, "action")
    hd = _command(action, "hardness", cmd_cog, "curl one finger around objects, recorded",
                  "Cog's hardness protocol (seed 002 section 4.2.1): each object is held in "
                  "front of the palm and one finger folds in 3 s, holds 2 s, straightens in 3 s "
                  "(PID position control on the 8-bit potentiometer); every 0.14 s the pots, "
                  "motor currents, 15 FSRs and 4 palm strips are recorded as yarpdatadumper "
                  "dumps (/cogHand/pot:o, current:o, fsr:o, strip:o) with a ground-truth "
                  "sidecar. Running the same command again resumes it after its last whole "
                  "trial. `devrobot dataset build OUT --kind cog` reads it.",
                  parents=(_NO_PROGRESS,),
                  epilog="example:\n  devrobot cog hardness --objects 8 --trials 10 --seed 1 "
                         "--out runs/cog-hard")  # fmt: skip
    hd.add_argument(
        "--objects",
        default="8",
        help="how many of cog-1..cog-8 (softest first), or names: cog-1,cog-test-a",
    )
    hd.add_argument("--trials", type=int, default=10, help="curls per object")
    hd.add_argument("--finger", choices=["index", "middle", "ring"], default="middle",
                    help="the finger that curls")  # fmt: skip
    sl = _command(action, "slip", cmd_cog, "grasp an object and make it slip, recorded",
                  "Cog's slip trials (seed 002 section 4.2.2): the hand grasps the object, the "
                  "support lets go, the grip settles (non-slip), then the grip loosens or the "
                  "object is loaded until it slips; the hand grips hard and, if it caught it, "
                  "settles again. The slip label is the simulator's ground truth: the object's "
                  "displacement relative to the hand since the grip settled > 3 mm. Recorded "
                  "like `cog hardness`, resumed the same way.", parents=(_NO_PROGRESS,),
                  epilog="example:\n  devrobot cog slip --object paper-cup --slips 50 --seed 1 "
                         "--out runs/cog-slip")  # fmt: skip
    sl.add_argument("--object", default="paper-cup", help="the object (default: the paper cup)")
    sl.add_argument("--slips", type=int, default=50, help="slip trials")
    for p in (hd, sl):
        p.add_argument("--seed", type=int, default=1, help="run seed (trial k: its own seed)")
        p.add_argument("--out", required=True, help="output folder (resumed if it holds one)")
        p.add_argument("--workers", type=int, default=1, help="processes running trials")
    return action


# ----------------------------------------------------------------------------------------------
# Running a command
# ----------------------------------------------------------------------------------------------

_DASH_VALUES = ("--grid",)  # options whose value may start with '-' (a negative side)


def _attach_dash_values(argv: list[str]) -> list[str]:
    """`--grid -3x5` -> `--grid=-3x5`, so that argparse takes the value instead of reading an
    option and the grid check can say what is wrong with it."""
    out: list[str] = []
    for token in argv:
        if out and out[-1] in _DASH_VALUES and re.match(r"^-\d", token):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def _interrupted(args: argparse.Namespace) -> str | None:
    """What to run to continue an interrupted command (with the run's own paths)."""
    command = getattr(args, "command", None)
    if command == "babble" and (args.resume or args.out):
        path = shlex.quote(str(args.resume or args.out))
        return f"`devrobot babble --resume {path}` continues the session"
    if command == "demo":
        return f"`devrobot demo --out {shlex.quote(str(args.out))}` again resumes it"
    if command == "grasp" and args.action == "learn":
        return f"the same `devrobot grasp learn ... --out {shlex.quote(str(args.out))}` resumes it"
    if command == "grasp" and args.action == "evolve":
        return f"the same `devrobot grasp evolve ... --out {shlex.quote(str(args.out))}` resumes it"
    if command == "haptic":
        out = shlex.quote(str(args.out))
        return f"the same `devrobot haptic explore ... --out {out}` resumes it"
    if command == "experiment":
        out = f" --out {shlex.quote(str(args.out))}" if args.out else ""
        return f"`devrobot experiment run {shlex.quote(str(args.config))}{out}` again resumes it"
    return None


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_attach_dash_values(sys.argv[1:] if argv is None else list(argv)))
    from devrobot.progress import ProgressBar, reporting

    label = getattr(args, "progress_bar", None)
    bar = ProgressBar(*label, enabled=not args.no_progress) if label else None
    try:  # the bar closes (leaving the with block) before a message is printed
        with bar or nullcontext(), reporting(bar):
            return args.func(args)
    except (ConfigError, FileExistsError, FileNotFoundError, ValueError) as exc:
        print(f"devrobot: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        hint = _interrupted(args)
        print(f"devrobot: interrupted{'; ' + hint if hint else ''}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
