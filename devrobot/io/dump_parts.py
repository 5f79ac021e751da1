"""Which robot part a yarpdatadumper port streams: port names -> :data:`PARTS`.

:func:`part_of_port` reads a port name (``/icubSim/skin/left_hand_comp`` -> ``left_hand``);
:func:`map_ports_to_parts` turns the ``{port: folder}`` found by
:func:`devrobot.io.dump_reader.find_port_dumps` into ``{part: folder}``, optionally with an
explicit, validated ``{part: port}`` mapping.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

from devrobot.io.dump_problems import note

__all__ = ["PARTS", "PortMappingError", "map_ports_to_parts", "part_of_port"]


#: The robot parts a session records: joint ports first, then the four skin parts.
PARTS = (
    "torso",
    "left_arm",
    "right_arm",
    "left_hand",
    "left_forearm",
    "right_hand",
    "right_forearm",
)

_PART_PORT = re.compile(
    r"^/[^/\s]+/(?:(?P<joints>torso|left_arm|right_arm)(?P<state>/state:o)?"
    r"|skin/(?P<skin>(?:left|right)_(?:hand|forearm))(?P<comp>_comp)?)/?$"
)


class PortMappingError(ValueError):
    """An explicit port -> part mapping names an unknown part or port, or a part twice."""


def part_of_port(port_name: str) -> str | None:
    """The part (one of :data:`PARTS`) whose data ``port_name`` streams, or None.

    The first path element is the robot (``/icub`` on the real robot, ``/icubSim`` in the
    simulator, any other name too); then ``<part>[/state:o]`` for torso and arms and
    ``skin/<part>[_comp]`` for hands and forearms::

        /icubSim/skin/left_hand_comp -> "left_hand"     /icub/left_arm/state:o -> "left_arm"
        /icub/skin/right_forearm     -> "right_forearm" /icub/torso            -> "torso"
        /icub/skin/torso_comp        -> None (torso skin)  /icub/head/state:o  -> None
    """
    m = _PART_PORT.match(port_name.strip())
    if m is None:
        return None
    return m.group("joints") or m.group("skin")


def _port_rank(port_name: str) -> int:
    """0 for the usual port of a part (``state:o``, ``_comp``), 1 for the bare name."""
    m = _PART_PORT.match(port_name.strip())
    return 0 if m is not None and (m.group("state") or m.group("comp")) else 1


def _check_mapping(ports: Mapping[str, Path], mapping: Mapping[str, str]) -> dict[str, str]:
    """Validate an explicit mapping; returns ``{part: port}``."""
    if not isinstance(mapping, Mapping):
        raise PortMappingError(f"expected a mapping {{part: port}}, got {type(mapping).__name__}")
    by_folder = {Path(folder).name: port for port, folder in ports.items()}
    out: dict[str, str] = {}
    for key, value in mapping.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise PortMappingError(f"expected part and port names, got {key!r}: {value!r}")
        if key in PARTS:
            part, port = key, value
        elif value in PARTS:
            part, port = value, key
        else:
            raise PortMappingError(
                f"mapping entry {key!r}: {value!r} names no part; parts are {', '.join(PARTS)}"
            )
        if port not in ports:
            if port not in by_folder:
                raise PortMappingError(
                    f"mapping {part}={port!r}: no such port among the dumps "
                    f"(found: {', '.join(sorted(ports)) or 'none'})"
                )
            port = by_folder[port]
        if part in out and out[part] != port:
            raise PortMappingError(f"mapping gives part {part} twice: {out[part]!r} and {port!r}")
        other = next((p for p, q in out.items() if q == port and p != part), None)
        if other is not None:
            raise PortMappingError(f"mapping gives port {port!r} to two parts: {other}, {part}")
        out[part] = port
    return out


def map_ports_to_parts(
    ports: Mapping[str, Path],
    mapping: Mapping[str, str] | None = None,
    *,
    warnings_out: list[str] | None = None,
) -> dict[str, Path]:
    """``{part: folder}`` for the dumps :func:`find_port_dumps` found (``{port: folder}``).

    Parts come from the port names (:func:`part_of_port`). ``mapping`` (``{part: port}``; a
    ``{port: part}`` entry is accepted too; a port may also be given by its folder name)
    overrides that for the parts it names and is validated: an unknown part or port, or a
    part or port given twice, raises :class:`PortMappingError`. Ports that map to no part,
    ports the mapping overrides and a second port of an already mapped part (``_comp`` and
    ``state:o`` ports win over bare names, then sorted order) are reported as
    :class:`DumpWarning` or appended to ``warnings_out``. The result is ordered as
    :data:`PARTS`; parts without a port are absent.
    """
    explicit = _check_mapping(ports, mapping) if mapping else {}
    used = set(explicit.values())
    candidates: dict[str, list[str]] = {}
    for port in sorted(ports):
        if port in used:
            continue
        part = part_of_port(port)
        if part is None:
            note(
                f"port {port!r} ({ports[port]}): not the port of a known part "
                f"({', '.join(PARTS)}); ignored",
                warnings_out,
            )
        elif part in explicit:
            note(
                f"port {port!r} ({ports[port]}): part {part} is mapped explicitly to "
                f"{explicit[part]!r}; ignored",
                warnings_out,
            )
        else:
            candidates.setdefault(part, []).append(port)
    chosen = dict(explicit)
    for part, names in candidates.items():
        best = min(names, key=lambda p: (_port_rank(p), p))
        for other in names:
            if other != best:
                note(
                    f"port {other!r} ({ports[other]}): part {part} already streamed by "
                    f"{best!r}; ignored",
                    warnings_out,
                )
        chosen[part] = best
    return {part: Path(ports[chosen[part]]) for part in PARTS if part in chosen}
