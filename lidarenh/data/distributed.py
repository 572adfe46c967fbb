"""Validation and test scans under several processes: every scan evaluated exactly once.

Lightning shards an evaluation DataLoader with a DistributedSampler that pads the shards to
equal length by repeating scans, so a metric pooled over ranks would count some scans twice.
:func:`evaluation_sampler` gives the DataLoader Lightning's UnrepeatedDistributedSampler
instead (shards differ in length by at most one scan; Lightning keeps a sampler that is
already distributed), so pooled validation metrics equal the single-process ones.
"""

from __future__ import annotations

import torch.distributed as dist
from torch.utils.data import Dataset, Sampler


def evaluation_sampler(dataset: Dataset) -> Sampler | None:
    """An unrepeated, unshuffled shard of `dataset` for this process, or None (not sharded).

    None outside a multi-process group, and when there are fewer scans than processes: DDP
    needs every process to run at least one validation batch (its first forward syncs
    buffers), so Lightning's padding sampler stays in charge there.
    """
    if not (dist.is_available() and dist.is_initialized()):
        return None
    world = dist.get_world_size()
    if world < 2 or len(dataset) < world:
        return None
    from lightning.pytorch.overrides.distributed import UnrepeatedDistributedSampler

    return UnrepeatedDistributedSampler(dataset, num_replicas=world, rank=dist.get_rank(),
                                        shuffle=False)
