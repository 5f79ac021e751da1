"""The object library (SPEC 2.5): names, name patterns, specs, and every library object put on
the open tendon hand's palm in real physics (marked `physics`): what rests there, and what
is too big for this hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from devrobot.sim.grasp_scene import GraspScene
from devrobot.sim.objects import LIBRARY, MATERIALS, ObjectSpec, object_spec

# Too big for this hand: a sphere of 70 mm or more sits on the two palm ridges (72 mm apart
# outside), nothing holds it along the palm, and it rolls off over the fingers.
ROLL_OFF = ("sphere-70", "boccia", "boule")
# 110 mm long, longer than the palm: they bridge the heel of the hand and the knuckles and
# touch neither the palm pad's area nor the fingers' pads.
BRIDGE = ("block-1", "block-2")
PALM_LENGTH, PALM_HALF_WIDTH = 0.090, 0.042  # m (tendon13)


def test_library_names_are_their_own_specs():
    assert len(LIBRARY) == 18
    for name, spec in LIBRARY.items():
        assert spec.name == name
        assert object_spec(name) is spec


def test_seed_objects_have_their_papers_sizes_and_masses():
    boccia, block = object_spec("boccia"), object_spec("block-2")
    assert boccia.shape == "sphere" and boccia.size == (0.072,) and boccia.hollow
    assert block.shape == "box" and block.size == (0.110, 0.058, 0.050)
    bar = object_spec("gtac-bar")
    assert bar.size == (0.080, 0.102) and bar.mass == 0.0262  # r = 40 mm, 102 mm, 26.2 g
    assert object_spec("egg").mass == 0.040


@pytest.mark.parametrize(
    "name, shape, size",
    [
        ("sphere-55", "sphere", (0.055,)),
        ("sphere-42.5", "sphere", (0.0425,)),
        ("cylinder-45x90", "cylinder", (0.045, 0.090)),
        ("cylinder-45", "cylinder", (0.045, 0.080)),  # default length 80 mm
        ("box-40x50x60", "box", (0.040, 0.050, 0.060)),
    ],
)
def test_name_patterns_build_solid_specs(name, shape, size):
    spec = object_spec(name)
    assert (spec.name, spec.shape, spec.material) == (name, shape, "plastic")
    np.testing.assert_allclose(spec.size, size, rtol=1e-12)
    density = MATERIALS["plastic"][2]
    volume = {
        "sphere": lambda s: math.pi * s[0] ** 3 / 6,
        "cylinder": lambda s: math.pi * s[0] ** 2 / 4 * s[1],
        "box": lambda s: s[0] * s[1] * s[2],
    }[shape](size)
    assert spec.mass == pytest.approx(density * volume, abs=1e-4)  # rounded to 0.1 g
    assert object_spec(name, material="metal").mass > 20 * spec.mass


@pytest.mark.parametrize("name", ["cone-50", "sphere", "sphere-", "box-40x50", "Sphere-50",
                                  "sphere-50mm", "cylinder-1x2x3x4", "-50", ""])  # fmt: skip
def test_bad_names_say_what_a_name_looks_like(name):
    with pytest.raises(ValueError) as err:
        object_spec(name)
    text = str(err.value)
    assert repr(name) in text
    if name != "box-40x50":
        assert "sphere-<d>, cylinder-<d>[x<length>], box-<x>x<y>x<z> in mm" in text
        assert "boccia" in text  # the library's names are listed too
    else:
        assert "a box needs 3 sizes" in text


def test_sphere_with_two_sizes_is_refused():
    with pytest.raises(ValueError, match="a sphere needs 1 sizes"):
        object_spec("sphere-50x60")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"shape": "cone", "size": (0.05,)}, "shape must be one of"),
        ({"shape": "box", "size": (0.05, 0.05)}, "box needs 3 sizes > 0"),
        ({"shape": "sphere", "size": (-0.05,)}, "sphere needs 1 sizes > 0"),
        ({"shape": "sphere", "size": (0.05,), "mass": 0.0}, "mass must be > 0"),
        ({"shape": "sphere", "size": (0.05,), "material": "glass"}, "unknown material 'glass'"),
    ],
)
def test_spec_checks(kwargs, message):
    args = {"name": "x", "mass": 0.1, **kwargs}
    with pytest.raises(ValueError, match=message):
        ObjectSpec(**args)


@pytest.fixture(scope="module")
def dropped():
    """Every library object put on the open hand's palm (2 mm above it, one at a time, the
    hand reopened between them) and left 1 s (those that roll off 2 s); per name: where it
    ended (palm frame, m), its speed (m/s), the hand links touching it, the palm pad's force
    (N) and the scene's health."""
    out = {}
    with GraspScene() as s:
        s.step_physics(30)
        for name in LIBRARY:
            s.hand.open()
            s.step_physics(10)
            placed = s.place_object(name)
            start = s.object_in_palm_frame()
            s.advance(round((2.0 if name in ROLL_OFF else 1.0) / s.control_dt))
            speed, _ = s.backend.client.getBaseVelocity(placed.body)
            out[name] = {
                "start": start,
                "end": s.object_in_palm_frame(),
                "speed": float(np.linalg.norm(speed)),
                "contacts": s.object_contacts(),
                "palm_force": float(s.read_sensors().pad_force[0]),
                "weight": placed.spec.mass * 9.81,
                "health": s.is_healthy(),
            }
        s.remove_object()
        assert s.object is None and s.object_in_palm_frame() is None
    return out


@pytest.mark.physics
@pytest.mark.parametrize("name", [n for n in LIBRARY if n not in ROLL_OFF])
def test_object_falls_onto_the_palm_and_rests(dropped, name):
    """It settles on the palm (still after 1 s, touching the hand, over the palm, below where
    it started); the palm pad carries its whole weight, except the 110 mm blocks that bridge
    the heel of the hand and the knuckles, outside the pad."""
    d = dropped[name]
    assert d["health"] == ""
    assert d["speed"] < 0.01 and d["contacts"] >= 1
    x, y, z = d["end"]
    assert 0.0 < x < PALM_LENGTH and abs(y) < PALM_HALF_WIDTH
    assert z < d["start"][2]
    if name in BRIDGE:  # one end on the heel, the other on the knuckles: it tilts down
        assert d["palm_force"] == 0.0
    else:  # it fell the 2 mm gap, no more (it was not placed inside the hand)
        assert z > d["start"][2] - 0.0025
        assert d["palm_force"] == pytest.approx(d["weight"], rel=0.02)


@pytest.mark.physics
@pytest.mark.parametrize("name", ROLL_OFF)
def test_spheres_of_70_mm_and_more_roll_off_the_open_hand(dropped, name):
    """Too big for this hand: resting on both palm ridges, nothing stops them along the palm;
    within 2 s they have rolled off over the fingers and lie on the ground beyond them."""
    d = dropped[name]
    assert d["health"] == ""
    assert d["contacts"] == 0 and d["palm_force"] == 0.0
    assert d["end"][0] > PALM_LENGTH + 0.1  # well past the fingertips
    assert d["end"][2] < 0.0  # below the palm: on the ground
