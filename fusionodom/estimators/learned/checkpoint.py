"""Checkpoints of the learned estimators: one file, written atomically, checked on load.

A checkpoint is a ``torch.save`` of a plain dictionary (loadable with
``weights_only=True``, so loading runs no pickled code):

- ``format`` (:data:`FORMAT`), ``format_version``, ``package_version``;
- ``kind``: ``"dave"`` or ``"mask"``;
- ``model``: the architecture (``net``) and the input (``input``) configs as dicts,
  everything needed to rebuild the model for inference;
- ``state_dict``: the weights;
- ``train``: the full training config; ``optimizer``, ``scaler``: their states;
  ``epoch`` (epochs completed), ``history`` (per-epoch losses), ``best_val``,
  ``rng`` (torch's RNG state), so that ``--resume`` continues exactly.

Writing goes to a temporary file in the same directory that is then renamed over the
target, so an interrupted run never leaves a truncated checkpoint.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

import torch
from torch import nn

from fusionodom.errors import ConfigError
from fusionodom.io.atomic import atomic_path

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "package_version",
    "save_checkpoint",
    "load_checkpoint",
    "config_differences",
    "load_weights",
    "as_plain",
]

FORMAT = "fusionodom-checkpoint"
FORMAT_VERSION = 1


def package_version() -> str:
    """The installed fusionodom version (``"unknown"`` outside an installation)."""
    try:
        return metadata.version("fusionodom")
    except metadata.PackageNotFoundError:
        return "unknown"


def as_plain(value: Any) -> Any:
    """A dataclass (nested) as plain dicts, lists and scalars."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: as_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): as_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [as_plain(v) for v in value]
    return value


def save_checkpoint(path: str | Path, payload: Mapping[str, Any]) -> Path:
    """Write ``payload`` (with the format header added) atomically to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"format": FORMAT, "format_version": FORMAT_VERSION,
            "package_version": package_version(), **payload}
    with atomic_path(path) as tmp:
        torch.save(data, tmp)
    return path


def load_checkpoint(path: str | Path, kind: str) -> dict[str, Any]:
    """Read a checkpoint of ``kind`` (``"dave"`` or ``"mask"``) onto the CPU.

    Raises:
        ConfigError: the file is missing, is not a fusionodom checkpoint, is of another
            kind, or comes from a newer format.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(
            f"checkpoint {p} does not exist; train one with `fusionodom train {kind}`"
        )
    try:
        data = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a bad file
        raise ConfigError(f"{p}: not a readable torch checkpoint ({exc})") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ConfigError(f"{p}: not a fusionodom checkpoint (no '{FORMAT}' header)")
    if int(data.get("format_version", 0)) > FORMAT_VERSION:
        raise ConfigError(
            f"{p}: checkpoint format {data['format_version']} is newer than this fusionodom "
            f"({package_version()}, format {FORMAT_VERSION}); upgrade fusionodom"
        )
    if data.get("kind") != kind:
        raise ConfigError(
            f"{p}: a {data.get('kind')!r} checkpoint, but a {kind!r} one is needed "
            f"(train it with `fusionodom train {kind}`)"
        )
    return data


def config_differences(stored: Any, given: Any, prefix: str = "") -> list[str]:
    """``"field: checkpoint X, given Y"`` for every leaf where two plain configs differ."""
    stored, given = as_plain(stored), as_plain(given)
    if isinstance(stored, dict) and isinstance(given, dict):
        out = []
        for k in sorted(set(stored) | set(given)):
            name = f"{prefix}.{k}" if prefix else str(k)
            if k not in stored:
                out.append(f"{name}: not in the checkpoint, given {given[k]!r}")
            elif k not in given:
                out.append(f"{name}: checkpoint {stored[k]!r}, not given")
            else:
                out += config_differences(stored[k], given[k], name)
        return out
    return [] if stored == given else [f"{prefix}: checkpoint {stored!r}, given {given!r}"]


def load_weights(model: nn.Module, state: Mapping[str, torch.Tensor], where: str) -> None:
    """Load ``state`` into ``model`` exactly; any missing, extra or reshaped weight is an error."""
    own = model.state_dict()
    missing = sorted(set(own) - set(state))
    extra = sorted(set(state) - set(own))
    reshaped = sorted(k for k in set(own) & set(state) if own[k].shape != state[k].shape)
    if missing or extra or reshaped:
        parts = []
        if missing:
            parts.append(f"missing {missing[:5]}{' …' if len(missing) > 5 else ''}")
        if extra:
            parts.append(f"unexpected {extra[:5]}{' …' if len(extra) > 5 else ''}")
        if reshaped:
            k = reshaped[0]
            parts.append(
                f"{len(reshaped)} of other shape, e.g. {k}: checkpoint "
                f"{tuple(state[k].shape)}, model {tuple(own[k].shape)}"
            )
        raise ConfigError(
            f"{where}: the weights do not fit the architecture ({'; '.join(parts)}); the "
            "checkpoint was saved by another model configuration"
        )
    model.load_state_dict(state, strict=True)
