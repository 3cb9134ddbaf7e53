"""The per-node memory figure of run.json: the peak resident set during a block, reset before it."""
from __future__ import annotations

import sys

import numpy as np
import pytest

from propcover.core.memory import PeakMemory, peak_rss_mb

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


@linux
def test_the_peak_of_a_block_sees_its_allocation_and_not_the_ones_before():
    big = np.ones(300 * 2**20 // 8)  # 300 MiB, touched
    del big
    m = PeakMemory()
    small = np.ones(2**20)
    del small
    before = m.figures()["main"]
    m = PeakMemory()
    a = np.ones(200 * 2**20 // 8)
    a += 1
    del a
    during = m.figures()["main"]
    assert during - before > 150  # the 200 MiB array, not the 300 MiB one before the first block
    assert m.figures()["workers"] == 0.0


def test_a_process_that_is_gone_has_no_figure():
    assert peak_rss_mb(2**31 - 1) is None
