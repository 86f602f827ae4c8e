"""Refusing, at load time, a model that cannot fit in this machine's memory.

A scenario whose resolution is off by a few orders of magnitude (a cell of 1e-9 m, a
mesh of 2000^3 divisions) would otherwise spend minutes allocating before the operating
system kills it. The checks use a *low* bound of the bytes each element takes, so that
no run that could fit is refused.
"""

from __future__ import annotations

import os


def physical_memory() -> float | None:
    """This machine's physical memory in bytes, or None where the OS does not say."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return None


def too_large(count: float, least_bytes_each: float, what: str) -> str | None:
    """Why ``count`` items of at least ``least_bytes_each`` bytes cannot fit, or None.

    Returns a message fragment such as ``"about 1e+16 nodes, which need at least 3.9e+09
    GB, more than this machine's 25.3 GB"`` for a validator to complete.
    """
    memory = physical_memory()
    need = count * least_bytes_each
    if memory is None or need <= memory:
        return None
    return (f"about {count:.2g} {what}, which need at least {need / 1e9:.3g} GB, more "
            f"than this machine's {memory / 1e9:.3g} GB")
