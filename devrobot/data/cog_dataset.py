"""Cog recordings -> the cog dataset (`devrobot dataset build RUN --kind cog`). No pybullet.

THE CONTRACT (one row per sensor sample, every 0.14 s -- the 6811's recording rate, seed 002
section 4.2.1), columns:
    trial int64 (unique in the dataset), session int64 (the recording), seed int64 (the
    recording's seed), kind str (hardness | slip | grasp), object str, compliance int64 (the
    object's class 0..5, -1 when it has none), time float64 (s since the trial's start),
    finger str (the curled finger of a hardness trial, "" else), pot:<motor> (0..255),
    current:<motor> (counts 0..255), fsr:<sensor> (0..255), strip:<k> (contact position along
    palm strip k, 0..255, 0 = no contact) -- all int64 --, slip bool (ground truth),
    object_disp_m float64 (the object's displacement relative to the hand since the grip
    settled), split str (train | val | test, whole trials: never split inside a trial).

The values come from the dumps (`<out>/cogHand_*_o/data.log`, read by the project's dump
reader); trial, time, slip and displacement from the ground-truth sidecar, matched by the
sample's envelope count (seq), which all four ports share with the sidecar's rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from devrobot.data.preprocess import train_val_test_split
from devrobot.rng import make_rngs
from devrobot.sim.hands import cog as cog_hand

MOTORS = cog_hand.MOTORS
FSRS = cog_hand.FSR_NAMES
STRIPS = cog_hand.STRIPS
PORTS = ("pot", "current", "fsr", "strip")
PORT_COLUMNS = {
    "pot": [f"pot:{m}" for m in MOTORS],
    "current": [f"current:{m}" for m in MOTORS],
    "fsr": [f"fsr:{n}" for n in FSRS],
    "strip": [f"strip:{k}" for k in range(STRIPS)],
}


def cog_frame_columns() -> dict[str, str]:
    """Column -> dtype kind of a cog dataset's data.parquet (the contract above)."""
    cols = {"trial": "int64", "session": "int64", "seed": "int64", "kind": "str",
            "object": "str", "compliance": "int64", "time": "float64", "finger": "str"}  # fmt: skip
    for port in PORTS:
        cols.update({c: "int64" for c in PORT_COLUMNS[port]})
    cols.update({"slip": "bool", "object_disp_m": "float64", "split": "str"})
    return cols


@dataclass(frozen=True)
class CogDatasetConfig:
    """Split of whole trials: `test_fraction` of the trials to test, `val_fraction` of the
    rest to val, stratified by (kind, object), drawn from `seed`."""

    seed: int = 0
    test_fraction: float = 0.2
    val_fraction: float = 0.2

    def __post_init__(self) -> None:
        for name in ("test_fraction", "val_fraction"):
            v = getattr(self, name)
            if not 0.0 <= v < 1.0:
                raise ValueError(f"{name} must be in [0, 1), got {v}")


def session_frame(
    values: dict[str, tuple[np.ndarray, np.ndarray]],
    samples: pd.DataFrame,
    trials: list[dict],
    *,
    session: int,
    seed: int,
    where: str,
) -> pd.DataFrame:
    """The rows of one recording. `values`: port -> (seq (n,), values (n, width)) from the
    dumps; `samples`: the sidecar's samples.csv; `trials`: its trials.jsonl records. Rows are
    the samples present in every port and the sidecar; ValueError naming `where` when a port's
    width is wrong or a sample's trial is unknown."""
    seqs = samples["seq"].to_numpy(np.int64)
    keep = np.ones(len(seqs), bool)
    port_rows = {}
    for port in PORTS:
        seq, vals = values[port]
        width = len(PORT_COLUMNS[port])
        if vals.ndim != 2 or vals.shape[1] != width:
            raise ValueError(f"{where}: port {port} has {vals.shape[-1]} values, expected {width}")
        index = pd.Index(seq)
        if not index.is_unique:
            raise ValueError(f"{where}: port {port} repeats envelope counts")
        pos = index.get_indexer(seqs)
        keep &= pos >= 0
        port_rows[port] = (pos, vals)
    by_trial = {int(t["trial"]): t for t in trials}
    unknown = sorted(set(samples["trial"].astype(int)) - set(by_trial))
    if unknown:
        raise ValueError(f"{where}: samples of trial(s) {unknown[:5]} missing in trials.jsonl")
    s = samples[keep].reset_index(drop=True)
    trial = s["trial"].to_numpy(np.int64)
    meta = pd.DataFrame([by_trial[int(t)] for t in trial])
    out = {
        "trial": trial, "session": np.full(len(s), session, np.int64),
        "seed": np.full(len(s), seed, np.int64),
        "kind": meta["kind"].astype(str).to_numpy() if len(s) else np.array([], str),
        "object": meta["object"].astype(str).to_numpy() if len(s) else np.array([], str),
        "compliance": meta["compliance"].astype(np.int64).to_numpy() if len(s) else
        np.array([], np.int64),
        "time": s["time"].to_numpy(np.float64),
        "finger": meta["finger"].fillna("").astype(str).to_numpy() if len(s) else
        np.array([], str),
    }  # fmt: skip
    for port in PORTS:
        pos, vals = port_rows[port]
        picked = vals[pos[keep]]
        for k, col in enumerate(PORT_COLUMNS[port]):
            out[col] = np.rint(picked[:, k]).astype(np.int64)
    out["slip"] = s["slip"].to_numpy().astype(bool)
    out["object_disp_m"] = s["object_disp_m"].to_numpy(np.float64)
    frame = pd.DataFrame(out)
    for col in ("kind", "object", "finger"):
        frame[col] = pd.array(frame[col].tolist(), dtype="str")
    return frame


def assign_cog_splits(frame: pd.DataFrame, config: CogDatasetConfig) -> tuple[pd.DataFrame, dict]:
    """Renumber trials uniquely over sessions (trial = order of (session, trial)) and split
    whole trials, stratified by (kind, object). Returns (frame with split, split info)."""
    keys = frame["session"].to_numpy(np.int64) * 1_000_000 + frame["trial"].to_numpy(np.int64)
    groups = np.unique(keys, return_inverse=True)[1].astype(np.int64).reshape(-1)
    strata = np.char.add(frame["kind"].to_numpy(str), frame["object"].to_numpy(str))
    labels = np.unique(strata, return_inverse=True)[1].reshape(-1)
    rng = make_rngs(config.seed)["split"]
    split = train_val_test_split(len(frame), config.test_fraction, config.val_fraction, rng,
                                 stratify=labels, groups=groups)  # fmt: skip
    out = frame.assign(trial=groups)
    out["split"] = pd.array(np.asarray(split).tolist(), dtype="str")
    if (out.groupby("trial")["split"].nunique() > 1).any():
        raise RuntimeError("cog split: a trial straddles splits (a bug)")
    info = {
        "by": "trial", "stratified_by": "kind+object",
        "trials": {n: int(out.loc[out["split"] == n, "trial"].nunique())
                   for n in ("train", "val", "test")},
    }  # fmt: skip
    return out, info


def make_cog_card(frame: pd.DataFrame, *, split_info: dict, sources: list[str]) -> dict:
    per_kind = frame.groupby("kind")["trial"].nunique().to_dict() if len(frame) else {}
    return {
        "kind": "cog",
        "samples": int(len(frame)),
        "trials": int(frame["trial"].nunique()) if len(frame) else 0,
        "sessions": int(frame["session"].nunique()) if len(frame) else 0,
        "trials_per_kind": {str(k): int(v) for k, v in per_kind.items()},
        "objects": sorted(frame["object"].unique().tolist()) if len(frame) else [],
        "sample_period_s": 0.14,
        "slip_samples": int(frame["slip"].sum()),
        "split": split_info,
        "splits": {n: int((frame["split"] == n).sum()) for n in ("train", "val", "test")},
        "columns": list(frame.columns),
        "sources": sources,
    }


def format_cog_card(card: dict) -> str:
    lines = [
        "# Cog dataset", "",
        f"{card['samples']:,} samples (one per 0.14 s) of {card['trials']} trials from "
        f"{card['sessions']} recording(s).", "",
        f"- trials per kind: {card['trials_per_kind']}",
        f"- objects: {', '.join(card['objects'])}",
        f"- slip samples (ground truth): {card['slip_samples']:,}",
        f"- split by whole trials (stratified by kind and object): {card['split']['trials']}",
        f"- rows per split: {card['splits']}", "",
        "Columns: " + ", ".join(f"`{c}`" for c in card["columns"]), "",
    ]  # fmt: skip
    return "\n".join(lines)
