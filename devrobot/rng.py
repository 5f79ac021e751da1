"""One seeded Generator per run; children for world, controller, noise, split via SeedSequence.

Nothing in devrobot calls `np.random.*` module functions or `random`: every consumer receives a
Generator spawned here. The child names are fixed so that adding a consumer never changes the
streams of the others.
"""

from __future__ import annotations

import numpy as np

CHILDREN: tuple[str, ...] = (
    "world", "controller", "skin_noise", "ports", "split", "models", "hand_noise",
)  # fmt: skip


def make_rngs(seed: int) -> dict[str, np.random.Generator]:
    """Independent Generators for each named consumer, all derived from `seed`."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(len(CHILDREN))
    return {name: np.random.Generator(np.random.PCG64(ss)) for name, ss in zip(CHILDREN, children)}


def generator_state(rng: np.random.Generator) -> dict:
    """JSON-ready state of a Generator (for checkpoints)."""
    return rng.bit_generator.state


def set_generator_state(rng: np.random.Generator, state: dict) -> None:
    rng.bit_generator.state = state
