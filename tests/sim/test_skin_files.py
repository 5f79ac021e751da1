"""skinGui position files: the committed files are the generated layout, they load back into the
same taxel geometry, and a skin built from files feels the same contacts."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import SkinConfig
from devrobot.icub import SKIN_PARTS
from devrobot.io.skingui import SkinPositionsError, read_positions
from devrobot.sim.skin_layout import (
    REPO_POSITIONS_DIR,
    part_layout,
    read_part_layout,
    write_part_layout,
)


@pytest.mark.parametrize("part", SKIN_PARTS)
def test_committed_position_files_are_the_generated_layout(part, tmp_path):
    fresh = write_part_layout(part, tmp_path / f"{part}.txt")
    assert fresh.read_text() == (REPO_POSITIONS_DIR / f"{part}.txt").read_text()


@pytest.mark.parametrize("part", SKIN_PARTS)
def test_position_file_round_trip_keeps_every_taxel(part):
    generated = part_layout(part)
    loaded = read_part_layout(part, REPO_POSITIONS_DIR / f"{part}.txt")
    assert loaded.links == generated.links
    np.testing.assert_array_equal(loaded.chip_of_slot, generated.chip_of_slot)
    np.testing.assert_allclose(loaded.positions, generated.positions, atol=2e-6)  # 6 decimals
    np.testing.assert_allclose(loaded.normals, generated.normals, atol=2e-6)


def test_files_hold_the_whole_part_in_its_root_frame():
    data = read_positions(REPO_POSITIONS_DIR / "left_hand.txt")
    assert data.name == "left_hand" and data.spatial_sampling == "taxel"
    assert len(data) == 192
    fingers, palm = data.positions[:48], data.positions[96:144]  # index..little, palm
    # the four fingertips lie beyond the palm (hand frame -z points from wrist to fingers)
    assert fingers[data.valid[:48]][:, 2].max() < palm[data.valid[96:144]][:, 2].min()
    assert not data.valid[60:96].any() and not data.valid[144:].any()
    assert not data.valid[6::12].any() and not data.valid[10::12].any()  # thermal pads


def test_a_real_icub_style_file_loads_with_comments_and_missing_taxels(tmp_path):
    source = (REPO_POSITIONS_DIR / "left_forearm.txt").read_text().splitlines()
    rows = source[3:]
    rows[0] = "0 0 0 0 0 0"  # a dead taxel in the file
    text = "\n".join(
        ["// exported from skinGui", "name left_forearm_V1", "spatial_sampling   taxel",
         "[calibration]"] + rows + ["", "[taxel2Repr]", "0 1 2"]
    )  # fmt: skip
    path = tmp_path / "left_forearm.txt"
    path.write_text(text)
    layout = read_part_layout("left_forearm", path)
    assert layout.chip_of_slot[0] == -1 and layout.links[0] == ""
    assert (layout.chip_of_slot >= 0).sum() == 229


def test_wrong_row_count_is_a_clear_error(tmp_path):
    path = tmp_path / "left_hand.txt"
    lines = (REPO_POSITIONS_DIR / "left_hand.txt").read_text().splitlines()[:-5]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(SkinPositionsError, match="187 rows, expected 192"):
        read_part_layout("left_hand", path)


@pytest.mark.physics
def test_skin_from_files_feels_what_the_builtin_skin_feels():
    from devrobot.sim.scene import SelfTouchScene

    builtin = SelfTouchScene(skin=SkinConfig(mode="icubsim"))
    from_files = SelfTouchScene(
        skin=SkinConfig(mode="icubsim", positions_dir=str(REPO_POSITIONS_DIR))
    )
    try:
        hands_together = builtin.torso.rest_motors_deg.copy()
        for offset in (3, 19):
            hands_together[offset : offset + 4] = [-20.0, 30.0, 45.0, 95.0]
        for scene in (builtin, from_files):
            scene.torso.set_position_targets(hands_together)
            scene.advance(160)
        a, b = builtin.read_skin(), from_files.read_skin()
        assert any(a.ports[p].any() for p in SKIN_PARTS)
        for part in SKIN_PARTS:
            np.testing.assert_array_equal(a.ports[part], b.ports[part])
    finally:
        builtin.close()
        from_files.close()
