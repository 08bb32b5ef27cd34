import platform
import resource
import sys

import pytest
import torch

from uarrl.utils import keep_freed_memory, torch_threads


def test_torch_threads_sets_the_count_and_restores_it_after_an_error():
    before = torch.get_num_threads()
    with pytest.raises(RuntimeError, match="inside"):
        with torch_threads(1):
            assert torch.get_num_threads() == 1
            raise RuntimeError("inside")
    assert torch.get_num_threads() == before
    with torch_threads(None):  # None leaves torch's setting
        assert torch.get_num_threads() == before


@pytest.mark.skipif(not sys.platform.startswith("linux") or platform.libc_ver()[0] != "glibc",
                    reason="glibc's mallopt")
def test_keep_freed_memory_stops_page_faults_of_repeated_allocations():
    assert keep_freed_memory() is True

    def churn():  # an update's pattern: a few hundred 256 KB blocks allocated, then freed
        blocks = [torch.empty(256, 256).fill_(1.0) for _ in range(200)]
        del blocks

    churn()  # the heap grows once
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(20):
        churn()
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    # 20 x 200 blocks of 64 pages each would be 256,000 faults if every block were mapped afresh
    assert faults < 2000
