"""torch ``Dataset``s over radar logs: single scans for DAVE-NN, scan pairs for G.

Scans are decoded inside ``__getitem__`` (so in the DataLoader workers); each worker
opens its own :class:`~fusionodom.io.RadarLog` views lazily. Ground truth comes from
the logs' ``gt/`` files; scans without it are left out (and counted).

Augmentation keeps the physics true. The lateral mirror ``y → −y`` maps a drive onto
the mirrored drive of the mirrored world: Cartesian images flip their columns (the y
axis), polar forms their azimuth order (``α → −α``), and the labels ``t_y`` and ``θ``
change sign; the up-chirp rows stay channel 0, the down-chirp rows channel 1. (The
sweep then turns the other way, which the zig-zag does not depend on.) Nothing else is
applied: a rotation of one scan would change the body-frame direction of travel that
its zig-zag encodes. Each sample's draw depends only on ``(seed, epoch, index)``, so
runs are reproducible whatever the number of workers: a sampler may yield
``(index, epoch)`` keys (:class:`EpochKeys`), which reach persistent workers too.

G's images are built by the correlative estimator's own :func:`~fusionodom.estimators.
correlative.scan_image` with its ``conditioning`` and ``deskew`` settings, so training
sees what inference sees; the de-skew twist of each scan comes from the estimator's
:class:`~fusionodom.estimators.motion_source.MotionSource` (the scan's Doppler fit for
the velocity), fed the ground truth where inference feeds its own last estimate
(:func:`training_twist`).

With ``cache=True`` each decoded sample (before augmentation) is kept in memory by the
process that decoded it, so only the first epoch pays for decoding (DAVE-NN's ``ncc``
input is 36 kB a scan; G's 128² 2-channel image 128 kB).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import Dataset, Sampler

from fusionodom.core import RadarScan
from fusionodom.errors import ConfigError
from fusionodom.estimators.correlative import CorrelativeConfig, scan_image
from fusionodom.estimators.learned import DaveInputConfig, dave_input
from fusionodom.estimators.motion_source import MotionSource
from fusionodom.geometry import log as se2_log
from fusionodom.io import RadarLog
from fusionodom.radar.deskew import DeskewSettings

__all__ = [
    "DaveScanDataset",
    "MaskPairDataset",
    "EpochKeys",
    "ShardSampler",
    "mirror_target",
    "training_twist",
]

log = logging.getLogger(__name__)


def mirror_target(target: np.ndarray) -> np.ndarray:
    """``(t_x, t_y, θ)`` of the mirrored drive: ``(t_x, −t_y, −θ)``."""
    return target * np.array([1.0, -1.0, -1.0])


def training_twist(
    lg: RadarLog, k: int, scan: RadarScan, settings: DeskewSettings
) -> np.ndarray | None:
    """The de-skew twist ``(v_x, v_y, ω)`` of scan ``k`` (decoded: ``scan``) as inference uses it.

    The correlative estimator images scan ``k`` with :class:`MotionSource`: the linear
    velocity from the scan's own Doppler fit (``velocity_source`` ``auto``/``doppler``),
    the yaw rate (and, for ``previous``, everything) from its last estimate: that of
    the pair ``(k−1, k)`` with ``refine`` (the second pass), else of ``(k−2, k−1)``.
    Training uses the same source with the ground truth of that pair in place of the
    estimate (at the start of a log, the first pair's). With ``lookahead=1`` (log
    replay passes the next scan) inference de-skews scan ``k`` with its own sweep's
    twist, the pair ``(k, k+1)``; training then uses that pair's ground truth
    (:meth:`MotionSource.sweep_twist`), and the last scan of a log the causal one, as
    inference does. ``None``: no compensation.
    """
    if not settings.active:
        return None
    motion = MotionSource(settings)
    if settings.lookahead and k + 1 < len(lg):
        pose = lg.gt_relative(k + 1)
        dt = (int(lg.timestamps[k + 1]) - int(lg.timestamps[k])) * 1e-6
        if pose is not None and dt > 0:
            return motion.sweep_twist(scan, se2_log(pose) / dt)[1]
    j = min(max(k if settings.refine else k - 1, 1), len(lg) - 1)
    pose = lg.gt_relative(j)
    dt = (int(lg.timestamps[j]) - int(lg.timestamps[j - 1])) * 1e-6
    if pose is not None and dt > 0:
        motion.set_prior(se2_log(pose) / dt)
    return motion.twist(scan)


class EpochKeys(Sampler):
    """Wrap a sampler (with ``set_epoch``) to yield ``(index, epoch)`` keys."""

    def __init__(self, sampler: Any) -> None:
        self.sampler = sampler
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        """Set the epoch of the keys and of the wrapped sampler."""
        self.epoch = int(epoch)
        self.sampler.set_epoch(epoch)

    def __iter__(self) -> Iterator[tuple[int, int]]:
        return ((int(i), self.epoch) for i in self.sampler)

    def __len__(self) -> int:
        return len(self.sampler)


class ShardSampler(Sampler):
    """Indices ``rank, rank + world, …`` in order: every sample exactly once over all ranks.

    (``DistributedSampler`` pads the shards to equal length by repeating samples, which
    would count some validation samples twice.)
    """

    def __init__(self, n: int, rank: int, world: int) -> None:
        self.n, self.rank, self.world = int(n), int(rank), int(world)

    def set_epoch(self, epoch: int) -> None:
        """Nothing to reshuffle (for :class:`EpochKeys`)."""

    def __iter__(self) -> Iterator[int]:
        return iter(range(self.rank, self.n, self.world))

    def __len__(self) -> int:
        return len(range(self.rank, self.n, self.world))


class _LogDataset(Dataset):
    """Shared bookkeeping: the logs, the per-item (log, index, target) list, epochs."""

    def __init__(
        self, logs: Sequence[str | Path], *, seed: int, mirror_prob: float, cache: bool = False
    ) -> None:
        self.cache = bool(cache)
        self._cached: dict[Any, Any] = {}
        self.paths = [str(p) for p in logs]
        if not self.paths:
            raise ConfigError("no logs given to train or validate on")
        self.seed = int(seed)
        self.mirror_prob = float(mirror_prob)
        self.epoch = 0
        self._logs: dict[int, RadarLog] = {}
        self.items: list[tuple[int, int, np.ndarray]] = []
        self.left_out = 0
        for li, p in enumerate(self.paths):
            lg = RadarLog(p)
            if not lg.has_ground_truth:
                raise ConfigError(f"{p}: no gt/radar_odometry.csv; training needs ground truth")
            self._logs[li] = lg
            for k, target in self._targets(lg):
                if target is None:
                    self.left_out += 1
                else:
                    self.items.append((li, k, np.asarray(target, dtype=np.float64)))
        if not self.items:
            raise ConfigError(f"no usable samples with ground truth in {', '.join(self.paths)}")
        if self.left_out:
            log.warning("WARNING: %d samples without ground truth left out", self.left_out)

    def _targets(self, lg: RadarLog):  # pragma: no cover - overridden
        raise NotImplementedError

    def set_epoch(self, epoch: int) -> None:
        """Choose the augmentation draws of ``epoch`` (call before iterating)."""
        self.epoch = int(epoch)

    def log(self, li: int) -> RadarLog:
        """The (per-process) log view ``li``."""
        if li not in self._logs:
            self._logs[li] = RadarLog(self.paths[li])
        return self._logs[li]

    def _key(self, key: int | tuple[int, int]) -> tuple[int, int]:
        if isinstance(key, tuple):
            return int(key[0]), int(key[1])
        return int(key), self.epoch

    def _mirrored(self, index: int, epoch: int) -> bool:
        if self.mirror_prob <= 0:
            return False
        rng = np.random.default_rng([self.seed, epoch, index, 17])
        return bool(rng.random() < self.mirror_prob)

    def _memo(self, key: Any, make: Any) -> Any:
        if not self.cache:
            return make()
        if key not in self._cached:
            self._cached[key] = make()
        return self._cached[key]

    def __len__(self) -> int:
        return len(self.items)

    def __getstate__(self) -> dict:
        # Workers reopen the logs (file handles and caches do not cross processes).
        return {**self.__dict__, "_logs": {}, "_cached": {}}


class DaveScanDataset(_LogDataset):
    """Single scans and their own-sweep motion ``T_k → T_{k+1}`` (DAVE-NN).

    Items are ``(x, target)``: ``x`` the ``input.shape`` float32 tensor, ``target`` the
    ``(3,)`` float32 ground truth ``(t_x, t_y, θ)`` of scan k+1 in scan k's frame.
    """

    def __init__(
        self,
        logs: Sequence[str | Path],
        input_config: DaveInputConfig,
        *,
        seed: int = 0,
        mirror_prob: float = 0.0,
        cache: bool = False,
    ) -> None:
        self.input_config = input_config
        super().__init__(logs, seed=seed, mirror_prob=mirror_prob, cache=cache)

    def _targets(self, lg: RadarLog):
        t = lg.timestamps
        for k in range(len(lg) - 1):
            yield k, lg.gt_between(int(t[k]), int(t[k + 1]))

    def __getitem__(self, key: int | tuple[int, int]) -> tuple[torch.Tensor, torch.Tensor]:
        index, epoch = self._key(key)
        li, k, target = self.items[index]
        x = self._memo(index, lambda: dave_input(self.log(li)[k], self.input_config))
        if self._mirrored(index, epoch):
            # Cartesian: columns are y; polar / ncc: rows are azimuth (α → −α).
            axis = -1 if self.input_config.kind == "cartesian" else -2
            x = np.flip(x, axis=axis)
            target = mirror_target(target)
        return torch.from_numpy(np.ascontiguousarray(x)), torch.from_numpy(
            target.astype(np.float32)
        )


class MaskPairDataset(_LogDataset):
    """Consecutive scan pairs as Cartesian images and their relative pose (G).

    Items are ``(prev, cur, target)``: two ``(C, N, N)`` float32 images in the
    correlative estimator's form for ``image`` (conditioned and de-skewed by its
    settings, :func:`training_twist`) and the ``(3,)`` float32 ground truth of scan k
    in scan k−1's frame.
    """

    def __init__(
        self,
        logs: Sequence[str | Path],
        image: CorrelativeConfig,
        *,
        seed: int = 0,
        mirror_prob: float = 0.0,
        cache: bool = False,
    ) -> None:
        self.image = image
        super().__init__(logs, seed=seed, mirror_prob=mirror_prob, cache=cache)

    def _targets(self, lg: RadarLog):
        for k in range(1, len(lg)):
            yield k, lg.gt_relative(k)

    def _image(self, li: int, k: int) -> np.ndarray:
        def make() -> np.ndarray:
            lg = self.log(li)
            scan = lg[k]
            return scan_image(scan, self.image, training_twist(lg, k, scan, self.image.deskew))

        return self._memo((li, k), make)

    def __getitem__(
        self, key: int | tuple[int, int]
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        index, epoch = self._key(key)
        li, k, target = self.items[index]
        a, b = self._image(li, k - 1), self._image(li, k)
        if self._mirrored(index, epoch):
            a, b = np.flip(a, axis=-1), np.flip(b, axis=-1)
            target = mirror_target(target)
        return (
            torch.from_numpy(np.ascontiguousarray(a)),
            torch.from_numpy(np.ascontiguousarray(b)),
            torch.from_numpy(target.astype(np.float32)),
        )
