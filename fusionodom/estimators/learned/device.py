"""Which torch device a learned estimator or a training run uses."""

from __future__ import annotations

import torch

from fusionodom.errors import ConfigError

__all__ = ["DEVICES", "resolve_device"]

#: Accepted device options: ``auto`` takes the GPU when there is one.
DEVICES = ("cpu", "cuda", "auto")


def resolve_device(option: str) -> torch.device:
    """The torch device for ``option`` (``cpu``, ``cuda``, ``cuda:N`` or ``auto``).

    Raises:
        ConfigError: an unknown option, or ``cuda`` on a machine without a usable GPU.
    """
    opt = str(option)
    if opt == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if opt != "cpu" and not opt.startswith("cuda"):
        raise ConfigError(f"device must be one of {', '.join(DEVICES)} (or cuda:N), got {opt!r}")
    try:
        dev = torch.device(opt)
    except (RuntimeError, TypeError) as exc:
        raise ConfigError(f"device {opt!r} is not a torch device: {exc}") from exc
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"device {opt!r} asked for, but torch sees no CUDA GPU; use cpu or auto")
    return dev
