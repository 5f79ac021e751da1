"""Compatibility names: the yarpdatadumper code now lives in four modules.

:mod:`devrobot.io.dump_writer` (folders, float styles, writers), :mod:`devrobot.io.dump_reader`
(``info.log``/``data.log`` reading), :mod:`devrobot.io.dump_problems` (the problem report) and
:mod:`devrobot.io.dump_parts` (port names -> robot parts). This module only re-exports their
public names for code that still imports ``devrobot.io.yarpdump``; new code imports the
modules themselves.
"""

from __future__ import annotations

from devrobot.io.dump_parts import PARTS, PortMappingError, map_ports_to_parts, part_of_port
from devrobot.io.dump_problems import (
    FLAG_KINDS,
    PROBLEM_KINDS,
    REJECT_KINDS,
    STREAM_KINDS,
    DumpFormatError,
    DumpWarning,
    ProblemReport,
)
from devrobot.io.dump_reader import (
    DATA_LOG,
    INFO_LOG,
    STAMP_MODES,
    InfoLog,
    ParsedLog,
    PortDump,
    find_port_dumps,
    parse_data_log,
    parse_info_log,
    read_info_log,
    read_port_dump,
)
from devrobot.io.dump_writer import (
    FLOAT_STYLES,
    DumpSet,
    PortDumpWriter,
    dump_folder_name,
    format_floats,
    unique_dump_folder,
)

__all__ = [
    "DATA_LOG",
    "FLAG_KINDS",
    "FLOAT_STYLES",
    "INFO_LOG",
    "PARTS",
    "PROBLEM_KINDS",
    "REJECT_KINDS",
    "STAMP_MODES",
    "STREAM_KINDS",
    "DumpFormatError",
    "DumpSet",
    "DumpWarning",
    "InfoLog",
    "ParsedLog",
    "PortDump",
    "PortDumpWriter",
    "PortMappingError",
    "ProblemReport",
    "dump_folder_name",
    "find_port_dumps",
    "format_floats",
    "map_ports_to_parts",
    "parse_data_log",
    "parse_info_log",
    "part_of_port",
    "read_info_log",
    "read_port_dump",
    "unique_dump_folder",
]
