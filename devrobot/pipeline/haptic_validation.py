"""How the T-MPSOM chain's open choices were made (issue 12): k-fold validation on the TRAINING
explorations only (SPEC 9: never on the held-out ones).

Fold k holds out the k-th exploration (in recording order) of every object, trains the chain
on the others exactly as the experiment does, and classifies the held-out ones by the nearest
object region of the SOM (`HapticChain.classify`); the score of a setting is the accuracy over
all folds and model seeds. Run::

    python -m devrobot.pipeline.haptic_validation runs/haptic_tmpsom/datasets/train \\
        --variant additive --set softmax=none --set softmax_tau=0.5 --set softmax_tau=1

prints one line per setting (each ``--set key=value`` is one candidate, applied to the
defaults of `devrobot.config.TMPSOMChainSettings`; ``--set ''`` the defaults themselves).
"""

from __future__ import annotations

import argparse
from dataclasses import fields, replace

import numpy as np

from devrobot.config import TMPSOMChainSettings
from devrobot.models.haptic_chain import Explorations, HapticChain
from devrobot.scale.mapping import map_calls

__all__ = ["fold_of", "fold_validation", "parse_change"]


def fold_of(data: Explorations) -> np.ndarray:
    """(E,) fold of each exploration: its rank among the explorations of its object."""
    fold = np.zeros(len(data), dtype=int)
    for name in dict.fromkeys(data.objects.tolist()):
        members = np.flatnonzero(data.objects == name)
        fold[members] = np.arange(len(members))
    return fold


def _fold_score(args: tuple) -> float:
    data, settings, seed, k = args
    fold = fold_of(data)
    fit_on = data.subset(np.flatnonzero(fold != k))
    held = data.subset(np.flatnonzero(fold == k))
    chain = HapticChain(settings, seed).fit(fit_on)
    return float(np.mean(chain.classify(held) == held.objects))


def fold_validation(
    data: Explorations,
    candidates: list[TMPSOMChainSettings],
    seeds=(1, 2),
    workers: int = 2,
) -> list[dict]:
    """[{"mean", "std", "values"}] validation accuracy of each candidate (module doc)."""
    folds = int(fold_of(data).max()) + 1
    if folds < 2:
        raise ValueError("fold validation needs >= 2 explorations of every object")
    jobs = [(data, s, int(seed), k) for s in candidates for seed in seeds for k in range(folds)]
    scores = np.asarray(map_calls(_fold_score, jobs, workers=workers)).reshape(len(candidates), -1)
    return [{"mean": float(r.mean()), "std": float(r.std()), "values": r.tolist()}
            for r in scores]  # fmt: skip


def parse_change(text: str) -> dict:
    """'key=value' -> {key: value typed like the TMPSOMChainSettings field}; '' -> {}."""
    if not text:
        return {}
    key, sep, value = text.partition("=")
    types = {f.name: type(getattr(TMPSOMChainSettings(), f.name))
             for f in fields(TMPSOMChainSettings)}  # fmt: skip
    if not sep or key not in types:
        raise ValueError(f"--set {text!r}: expected key=value with key one of {sorted(types)}")
    kind = types[key]
    if kind is bool:
        return {key: value.lower() in ("1", "true", "yes")}
    if kind is tuple:
        return {key: tuple(int(v) for v in value.split(","))}
    return {key: kind(value)}


def main(argv=None) -> int:
    from devrobot.pipeline.haptic_experiment import read_haptic

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dataset", help="the training explorations' haptic dataset")
    parser.add_argument("--variant", default="multiplicative")
    parser.add_argument("--set", action="append", default=[], dest="changes")
    parser.add_argument("--seeds", default="1,2")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    data = read_haptic(args.dataset)
    changes = [parse_change(c) for c in (args.changes or [""])]
    base = replace(TMPSOMChainSettings(), variant=args.variant)
    seeds = [int(s) for s in args.seeds.split(",")]
    results = fold_validation(data, [replace(base, **c) for c in changes], seeds, args.workers)
    for change, r in zip(args.changes or ["(defaults)"], results):
        print(f"{args.variant} {change}: validation accuracy {r['mean']:.3f} ± {r['std']:.3f} "
              f"({len(r['values'])} folds x seeds)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
