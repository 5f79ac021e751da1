"""Artificial evolution of the network specification (seed 004 §I, SPEC 3.2) with CMA-ES.

Library: `cma` (N. Hansen's CMA-ES). The genome (`devrobot.control.genome`) is a fixed-length
real vector with a bound per gene, and integer genes decode by rounding, which is the problem
CMA-ES is made for: a bounded, continuous, noisy black box of a few hundred dimensions with a
small population. Its ask / tell interface lets us evaluate a whole generation in parallel
processes, and because the evolution is a pure function of its seed and the fitness values it
was told, a checkpoint needs no pickle: `evolve` replays the recorded generations (ask, tell
the stored fitness) and continues, bit for bit as if it had never stopped. DEAP would need the
operators written by hand for such genomes and keeps its state in Python's global `random`.

Genes are searched in the unit cube ([0, 1] per gene, scaled to its bounds when decoded); the
search starts at the hand-designed specification with step size `sigma0`. `settings.genes`
picks the genes that evolve (`evolving_genes`); the others keep the template's values.
CMA-ES minimises, so it is told -fitness. Randomness: CMA-ES draws its samples through our
Generator (option `randn`), never through numpy's global state (`seed=nan` leaves it alone).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devrobot.config import EvolutionSettings
from devrobot.control.genome import (
    NetworkSpec,
    gene_bounds,
    gene_names,
    spec_from_vector,
    spec_to_dict,
    spec_to_vector,
)
from devrobot.io.atomic import atomic_write_json

CHECKPOINT_FORMAT = "devrobot.evolution/1"
FitnessFn = Callable[[list[NetworkSpec], int], list[float]]  # (specs, generation) -> fitness


@dataclass
class Generation:
    """One generation: its genomes (unit cube), their fitness and the running best."""

    index: int
    genomes: list[list[float]]
    fitness: list[float]
    wall_s: float

    @property
    def best(self) -> float:
        return max(self.fitness)

    @property
    def mean(self) -> float:
        return float(np.mean(self.fitness))


def evolving_genes(names: list[str], genes: str) -> np.ndarray:
    """Boolean mask over the genome: "parameters" (scalar genes and ligands), "structure"
    (also the four field sizes), "all"."""
    receptor = np.array(["receptors[" in n for n in names])
    shape = np.array([n.endswith(("_rows", "_cols")) for n in names])
    if genes == "all":
        return np.ones(len(names), dtype=bool)
    if genes == "structure":
        return ~receptor
    return ~receptor & ~shape


class Evolution:
    """CMA-ES over network specifications, resumable from its JSON checkpoint."""

    def __init__(self, settings: EvolutionSettings, template: NetworkSpec) -> None:
        import cma

        self.settings = settings
        self.template = template
        self.low, self.high = gene_bounds(template)
        self.span = np.where(self.high > self.low, self.high - self.low, 1.0)
        self.mask = evolving_genes(gene_names(template), settings.genes)
        self.start = np.clip(self.to_unit(spec_to_vector(template)), 0.0, 1.0)
        rng = np.random.Generator(np.random.PCG64(settings.seed))
        options = {
            "popsize": settings.population,
            "bounds": [0.0, 1.0],
            "seed": math.nan,  # leave numpy's global state alone
            "randn": lambda *shape: rng.standard_normal(shape),
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
            "CMA_diagonal": bool(settings.diagonal),
            "maxiter": settings.generations,
            "tolfun": 0.0,
            "tolflatfitness": settings.generations + 1,
            "tolfunhist": 0.0,
            "tolstagnation": settings.generations + 1,
        }
        self.es = cma.CMAEvolutionStrategy(self.start[self.mask].tolist(), settings.sigma0, options)
        self.generations: list[Generation] = []
        self.best_fitness = -math.inf
        self.best_genome: list[float] | None = None

    def to_unit(self, vector: np.ndarray) -> np.ndarray:
        return (np.asarray(vector, dtype=float) - self.low) / self.span

    def decode(self, genome: Sequence[float]) -> NetworkSpec:
        """The specification an evolving-genes genome (unit cube) stands for."""
        unit = self.start.copy()
        unit[self.mask] = np.clip(np.asarray(genome, dtype=float), 0.0, 1.0)
        return spec_from_vector(self.low + unit * self.span, self.template)

    def ask(self) -> list[list[float]]:
        return [np.asarray(x, dtype=float).tolist() for x in self.es.ask()]

    def tell(self, genomes: list[list[float]], fitness: list[float], wall_s: float) -> Generation:
        if len(genomes) != len(fitness) or not all(math.isfinite(f) for f in fitness):
            raise ValueError("tell: one finite fitness per genome is needed")
        self.es.tell([np.asarray(g) for g in genomes], [-f for f in fitness])
        gen = Generation(len(self.generations), genomes, [float(f) for f in fitness], wall_s)
        self.generations.append(gen)
        k = int(np.argmax(fitness))
        if fitness[k] > self.best_fitness:
            self.best_fitness, self.best_genome = float(fitness[k]), genomes[k]
        return gen

    # -- checkpoints ----------------------------------------------------------------------------
    def checkpoint(self) -> dict:
        return {
            "format": CHECKPOINT_FORMAT,
            "settings": self.settings.__dict__,
            "generations": [g.__dict__ for g in self.generations],
        }

    def replay(self, checkpoint: dict) -> None:
        """Re-tell the recorded generations: the strategy is then where it was when saved."""
        if checkpoint.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"not an evolution checkpoint (format {checkpoint.get('format')!r})")
        for record in checkpoint["generations"]:
            asked = self.ask()
            if not np.allclose(asked, record["genomes"], rtol=0, atol=1e-12):
                raise ValueError(
                    f"checkpoint generation {record['index']} does not match this evolution's "
                    "samples: other settings, template or library version"
                )
            self.tell(record["genomes"], record["fitness"], record["wall_s"])


def evolve(
    settings: EvolutionSettings,
    template: NetworkSpec,
    fitness: FitnessFn,
    out: str | Path,
    progress: Callable[[str], None] | None = None,
) -> Evolution:
    """Run (or resume) an evolution in `out`: checkpoint.json after every generation,
    best.json (the best specification so far), curve.json (best / mean per generation)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    evolution = Evolution(settings, template)
    path = out / "checkpoint.json"
    if path.exists():
        saved = json.loads(path.read_text())
        if saved.get("settings") != json.loads(json.dumps(settings.__dict__)):
            raise ValueError(f"{path}: another evolution's checkpoint (settings differ)")
        evolution.replay(saved)
        if progress:
            progress(f"resumed after generation {len(evolution.generations)}")
    while len(evolution.generations) < settings.generations:
        started = time.perf_counter()
        genomes = evolution.ask()
        values = fitness([evolution.decode(g) for g in genomes], len(evolution.generations))
        gen = evolution.tell(genomes, values, time.perf_counter() - started)
        atomic_write_json(path, evolution.checkpoint())
        write_best(evolution, out)
        if progress:
            progress(
                f"generation {gen.index + 1}/{settings.generations}: best {gen.best:.3f}, mean "
                f"{gen.mean:.3f}, best so far {evolution.best_fitness:.3f} ({gen.wall_s:.1f} s)"
            )
    write_best(evolution, out)
    return evolution


def write_best(evolution: Evolution, out: Path) -> None:
    """best.json: the best specification found so far and where it came from."""
    if evolution.best_genome is None:
        return
    atomic_write_json(
        out / "best.json",
        {
            "fitness": evolution.best_fitness,
            "generation": next(
                g.index for g in evolution.generations if evolution.best_genome in g.genomes
            ),
            "spec": spec_to_dict(evolution.decode(evolution.best_genome)),
        },
    )
    atomic_write_json(
        out / "curve.json",
        {
            "best": [g.best for g in evolution.generations],
            "mean": [g.mean for g in evolution.generations],
            "wall_s": [g.wall_s for g in evolution.generations],
        },
    )
