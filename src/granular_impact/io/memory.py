"""How much memory a step may still allocate.

The sizes of the large arrays (a video's row profiles, a depth grid) follow from an input's
header or table; checked against this budget before allocation, an input that is valid but too
large for the machine is refused in one line instead of swapping it or dying mid-way.
"""

from __future__ import annotations

import os
import resource


def budget() -> int:
    """Bytes this process may still allocate: the memory the system has available, and no more
    than its address-space limit (``RLIMIT_AS``) leaves."""
    available = _available_memory()
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        available = min(available, soft - _address_space())
    return max(available, 0)


def _available_memory() -> int:
    """Linux's MemAvailable (free memory plus the page cache it can drop), else free pages."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def _address_space() -> int:
    """Bytes of address space in use (Linux's /proc; 0 where it is not available)."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:
        return 0


def check(nbytes: float, what: str, error: type[Exception]) -> None:
    """Raise ``error`` naming ``what`` if ``nbytes`` exceed the budget."""
    room = budget()
    if nbytes > room:
        raise error(
            f"{what} needs {nbytes / 2**30:.3g} GiB of memory, more than the "
            f"{room / 2**30:.3g} GiB available"
        )
