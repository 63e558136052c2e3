"""ROS domain ids leased per process, so that runs on one machine never share a DDS graph.

A lock file per id under the temporary directory, held while the id is in use; the bench's
children and the node tests' processes take their ids here.
"""

from __future__ import annotations

import contextlib
import fcntl
import itertools
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterator

__all__ = ["lease_domain_id"]

DOMAINS = [d for d in range(1, 102) if d != 61]  # 61: the Makefile's default
LOCK_DIR = Path(tempfile.gettempdir()) / "chatter_monitor_ros_domains"
_leases = itertools.count()


@contextlib.contextmanager
def lease_domain_id() -> Iterator[int]:
    """A ROS_DOMAIN_ID no other bench or test process on this machine holds, while inside."""
    LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() * 7 + next(_leases)
    for k in range(len(DOMAINS)):
        domain = DOMAINS[(start + k) % len(DOMAINS)]
        with (LOCK_DIR / f"{domain}.lock").open("w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                continue
            yield domain
            return
    raise RuntimeError("every ROS domain id 1-101 is held by another process")
