"""CMA-ES evolution of the network specification: improves, resumes bit for bit, own RNG."""

from __future__ import annotations

import json

import numpy as np
import pytest

from devrobot.config import ConfigError, EvolutionSettings
from devrobot.control.evolution import Evolution, evolve, evolving_genes
from devrobot.control.genome import default_spec, gene_names

TEMPLATE = default_spec(None)


def toy_fitness(specs, generation):
    """Best at theta1 = 0.8, theta2 = 0.3, learning rate 0.05 (a smooth bowl)."""
    return [
        -((s.theta1 - 0.8) ** 2) - (s.theta2 - 0.3) ** 2 - (s.learning_rate - 0.05) ** 2
        for s in specs
    ]


def test_evolution_improves_a_fitness(tmp_path):
    evolution = evolve(EvolutionSettings(generations=8, population=8), TEMPLATE, toy_fitness,
                       tmp_path)  # fmt: skip
    best = [g.best for g in evolution.generations]
    assert max(best[-3:]) > best[0]
    saved = json.loads((tmp_path / "best.json").read_text())
    assert saved["fitness"] == pytest.approx(max(best))
    curve = json.loads((tmp_path / "curve.json").read_text())
    assert curve["best"] == best and len(curve["mean"]) == 8


class Killed(RuntimeError):
    pass


def test_killed_evolution_resumes_as_if_it_never_stopped(tmp_path):
    settings = EvolutionSettings(generations=5, population=6)
    whole = evolve(settings, TEMPLATE, toy_fitness, tmp_path / "whole")

    def dies_in_generation_3(specs, generation):
        if generation == 3:
            raise Killed
        return toy_fitness(specs, generation)

    with pytest.raises(Killed):
        evolve(settings, TEMPLATE, dies_in_generation_3, tmp_path / "killed")
    assert len(json.loads((tmp_path / "killed" / "checkpoint.json").read_text())
               ["generations"]) == 3  # fmt: skip
    np.random.seed(7)  # noqa: NPY002 -- numpy's global state must play no part
    resumed = evolve(settings, TEMPLATE, toy_fitness, tmp_path / "killed")
    assert [g.genomes for g in resumed.generations] == [g.genomes for g in whole.generations]
    assert (tmp_path / "killed" / "best.json").read_text() == (
        tmp_path / "whole" / "best.json"
    ).read_text()


def test_other_settings_do_not_resume_a_checkpoint(tmp_path):
    evolve(EvolutionSettings(generations=1, population=4), TEMPLATE, toy_fitness, tmp_path)
    with pytest.raises(ValueError, match="settings differ"):
        evolve(EvolutionSettings(generations=2, population=4, seed=2), TEMPLATE, toy_fitness,
               tmp_path)  # fmt: skip


def test_only_the_chosen_genes_evolve():
    names = gene_names(TEMPLATE)
    mask = evolving_genes(names, "parameters")
    assert not any("receptors[" in n for n, m in zip(names, mask) if m)
    assert not any(n.endswith(("_rows", "_cols")) for n, m in zip(names, mask) if m)
    assert "theta2" in [n for n, m in zip(names, mask) if m]
    evolution = Evolution(EvolutionSettings(population=4), TEMPLATE)
    spec = evolution.decode(evolution.ask()[0])
    assert spec.hidden_receptors == TEMPLATE.hidden_receptors  # receptors kept
    assert spec.hidden_shape == TEMPLATE.hidden_shape
    assert evolving_genes(names, "all").all()
    assert evolving_genes(names, "structure").sum() == mask.sum() + 4


def test_same_seed_same_samples_other_seed_other_samples():
    a = Evolution(EvolutionSettings(population=4, seed=3), TEMPLATE).ask()
    b = Evolution(EvolutionSettings(population=4, seed=3), TEMPLATE).ask()
    c = Evolution(EvolutionSettings(population=4, seed=4), TEMPLATE).ask()
    assert a == b and a != c
    assert all(0.0 <= x <= 1.0 for genome in a for x in genome)


def test_bad_settings_are_refused():
    with pytest.raises(ConfigError):
        EvolutionSettings(genes="receptors")
    with pytest.raises(ConfigError):
        EvolutionSettings(population=1)
    evolution = Evolution(EvolutionSettings(population=4), TEMPLATE)
    genomes = evolution.ask()
    with pytest.raises(ValueError, match="finite"):
        evolution.tell(genomes, [float("nan")] * 4, 0.0)
