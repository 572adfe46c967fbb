"""Moved to :mod:`lidarenh.io.atomic` (io and sim, below data, write through it).

This name stays only for ``lidarenh/odometry/evaluate.py``, which another branch is changing
now; delete this module once that import reads ``lidarenh.io.atomic``.
"""

from lidarenh.io.atomic import AtomicOutput, check_replaceable

__all__ = ["AtomicOutput", "check_replaceable"]
