"""File formats: yarpdatadumper dumps, skinGui position files and atomic file helpers."""
