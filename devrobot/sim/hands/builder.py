"""Hands by name, and their URDF files in `urdf/` written from the descriptions.

`python -m devrobot.sim.hands.builder` regenerates every hand's URDF; a test checks that the
committed files equal the generated ones (as `devrobot.sim.body_model` does for the torso).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from devrobot.sim.body_model import to_urdf
from devrobot.sim.hands.cog import build_cog
from devrobot.sim.hands.gtac import build_gtac
from devrobot.sim.hands.lucs import build_lucs
from devrobot.sim.hands.model import HandModel
from devrobot.sim.hands.tendon13 import build_tendon13

HANDS: dict[str, Callable[[], HandModel]] = {"tendon13": build_tendon13}
HANDS["lucs"] = build_lucs  # the Lucs Haptic Hand II (seed 000; Hands, part 3)
HANDS["cog"] = build_cog  # Hands, part 4: Cog's hand (seed 002)
HANDS["gtac"] = build_gtac  # Hands, part 2: the GTac-like hand (seed 003)
URDF_DIR = Path(__file__).resolve().parents[3] / "urdf"


def hand_model(name: str) -> HandModel:
    """The description of hand `name` (one of `HANDS`)."""
    try:
        return HANDS[name]()
    except KeyError:
        raise ValueError(f"unknown hand {name!r}; known: {', '.join(sorted(HANDS))}") from None


def hand_urdf(model: HandModel) -> str:
    """URDF text of a hand: joint damping 0 in the file (the tendon model applies it)."""
    return to_urdf(model.body, robot_name=f"devrobot_{model.name}", damping=lambda m, j: 0.0)


def urdf_file(name: str) -> Path:
    return URDF_DIR / f"{name}_hand.urdf"


def write_all() -> list[Path]:
    written = []
    for name in HANDS:
        path = urdf_file(name)
        path.write_text(hand_urdf(hand_model(name)))
        written.append(path)
    return written


if __name__ == "__main__":
    for p in write_all():
        print(f"wrote {p}")
