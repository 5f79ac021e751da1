"""Save and load fitted estimators as one NPZ file (no pickle) with JSON metadata inside.

Layout: every fitted attribute (name ending in ``_``) that is a number or a numeric array is an
NPZ entry ``attr/<name>``; fitted attributes that are JSON values (a training history dict, a
list of names, a bool) go into the header's ``json_attributes``; anything else (e.g. a list of
arrays) is not stored and must be rebuilt by the estimator's ``_restore_after_load``. The entry
``__metadata__`` holds UTF-8 JSON bytes::

    {"format": "devrobot-model", "format_version": 1, "class": "devrobot.models.som.SOM",
     "params": {...get_params()...}, "tuple_params": [...], "attributes": [...],
     "json_attributes": {...}, "metadata": {...caller's metadata, e.g. the seed...}}

Files are written atomically (a temp file renamed into place).

Only classes under ``devrobot.`` are rebuilt on load, so a file cannot import arbitrary code.
"""

from __future__ import annotations

import importlib
import io
import json
import numbers
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.io.atomic import atomic_write_bytes, atomic_write_json, fsync_dir

__all__ = ["FORMAT_VERSION", "ModelFileError", "load_model", "save_keras_atomic", "save_model"]

FORMAT_NAME = "devrobot-model"
FORMAT_VERSION = 1
_METADATA_KEY = "__metadata__"
_ATTRIBUTE_PREFIX = "attr/"


class ModelFileError(ValueError):
    """A model file is unreadable, corrupt, or does not match what was expected."""


def _json_params(params: dict[str, Any], path: Path) -> tuple[dict[str, Any], list[str]]:
    tuple_params = [name for name, value in params.items() if isinstance(value, tuple)]
    out = {name: list(value) if name in tuple_params else value for name, value in params.items()}
    try:
        json.dumps(out)
    except TypeError as exc:
        raise ModelFileError(
            f"{path}: estimator parameters are not JSON-serializable: {exc}"
        ) from exc
    return out, tuple_params


def save_model(path, estimator, metadata: dict[str, Any] | None = None) -> Path:
    """Write a fitted ``estimator`` and JSON-serializable ``metadata`` to ``path`` (.npz)."""
    path = Path(path)
    params, tuple_params = _json_params(estimator.get_params(deep=False), path)
    arrays: dict[str, np.ndarray] = {}
    json_attributes: dict[str, Any] = {}
    for name, value in vars(estimator).items():
        if not name.endswith("_") or name.startswith("_"):
            continue
        if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
            arrays[_ATTRIBUTE_PREFIX + name] = value
        elif isinstance(value, numbers.Number) and not isinstance(value, complex):
            arrays[_ATTRIBUTE_PREFIX + name] = np.asarray(value)
        elif isinstance(value, (dict, list, str)):
            try:
                json_attributes[name] = json.loads(json.dumps(value))
            except (TypeError, ValueError):
                pass  # not a JSON value: rebuilt by _restore_after_load
    if not arrays:
        raise ModelFileError(f"{path}: {type(estimator).__name__} has no fitted attributes")
    header = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "class": f"{type(estimator).__module__}.{type(estimator).__qualname__}",
        "params": params,
        "tuple_params": tuple_params,
        "attributes": sorted(name[len(_ATTRIBUTE_PREFIX) :] for name in arrays),
        "json_attributes": json_attributes,
        "metadata": metadata or {},
    }
    try:
        encoded = json.dumps(header, sort_keys=True).encode("utf-8")
    except TypeError as exc:
        raise ModelFileError(f"{path}: metadata is not JSON-serializable: {exc}") from exc
    arrays[_METADATA_KEY] = np.frombuffer(encoded, dtype=np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return atomic_write_bytes(path, buffer.getvalue())


def check_header(
    header: Any, source: Path, format_name: str, version: int, what: str
) -> dict[str, Any]:
    """Check a model file's JSON header names `format_name` at `version`; errors name `source`."""
    if not isinstance(header, dict) or header.get("format") != format_name:
        raise ModelFileError(f"{source}: not a devrobot {what} file")
    if header.get("format_version") != version:
        raise ModelFileError(
            f"{source}: {what} format version {header.get('format_version')!r} is not supported "
            f"(this devrobot reads version {version})"
        )
    return header


def _read_header(archive, path: Path) -> dict[str, Any]:
    if _METADATA_KEY not in archive.files:
        raise ModelFileError(f"{path}: not a devrobot model file (no {_METADATA_KEY} entry)")
    try:
        header = json.loads(bytes(archive[_METADATA_KEY]).decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{path}: corrupt model metadata: {exc}") from exc
    return check_header(header, path, FORMAT_NAME, FORMAT_VERSION, "model")


def _resolve_class(qualified: str, path: Path):
    module_name, _, class_name = str(qualified).rpartition(".")
    if not module_name.startswith("devrobot."):
        raise ModelFileError(f"{path}: refusing to load class {qualified!r} outside devrobot")
    try:
        return getattr(importlib.import_module(module_name), class_name)
    except (ImportError, AttributeError) as exc:
        raise ModelFileError(f"{path}: unknown model class {qualified!r}") from exc


def load_model(path, expected_class: type | None = None):
    """Read a file written by ``save_model``; returns ``(estimator, metadata)``.

    Raises ``ModelFileError`` (naming the file) if it is missing, corrupt, of another format
    version, or not of ``expected_class``.
    """
    path = Path(path)
    try:
        # open the file ourselves: np.load(path) leaks its handle on a corrupt zip
        with open(path, "rb") as handle:
            archive = np.load(handle, allow_pickle=False)
            if not isinstance(archive, np.lib.npyio.NpzFile):
                raise ModelFileError(f"{path}: not a devrobot model file (a bare .npy array)")
            header = _read_header(archive, path)
            cls = _resolve_class(header.get("class", ""), path)
            if expected_class is not None and cls is not expected_class:
                raise ModelFileError(
                    f"{path}: holds a {header['class']}, expected {expected_class.__qualname__}"
                )
            attributes = {}
            for name in header.get("attributes", []):
                key = _ATTRIBUTE_PREFIX + name
                if key not in archive.files:
                    raise ModelFileError(f"{path}: attribute {name!r} is missing")
                value = archive[key]
                attributes[name] = value.item() if value.ndim == 0 else value
    except ModelFileError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise ModelFileError(f"{path}: cannot read model file: {exc}") from exc
    params = dict(header.get("params", {}))
    for name in header.get("tuple_params", []):
        params[name] = tuple(params[name])
    try:
        estimator = cls(**params)
    except TypeError as exc:
        raise ModelFileError(f"{path}: parameters do not match {cls.__qualname__}: {exc}") from exc
    for name, value in attributes.items():
        setattr(estimator, name, value)
    for name, value in header.get("json_attributes", {}).items():
        setattr(estimator, name, value)
    if hasattr(estimator, "_restore_after_load"):
        estimator._restore_after_load()
    return estimator, header.get("metadata", {})


def save_keras_atomic(model, path: Path, header: dict[str, Any], sidecar: Path) -> None:
    """Write a Keras model to `path` (a `.keras` file) and its JSON `header` to `sidecar`,
    each atomically (temp file, fsync, rename); ModelFileError if the header is not JSON."""
    try:
        json.dumps(header)
    except TypeError as exc:
        raise ModelFileError(f"{path}: parameters or metadata are not JSON: {exc}") from exc
    # Keras insists on the .keras suffix, so the temp name keeps it
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}.keras")
    try:
        model.save(tmp)
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    atomic_write_json(sidecar, header)
    fsync_dir(path.parent)
