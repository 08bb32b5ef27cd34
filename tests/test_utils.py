import os
import platform
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from helpers import ROOT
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


def _spawned_workers(pid: int) -> list[int]:
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    return [int(c) for c in children if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]


def _alive(pid: int) -> bool:
    try:  # a zombie (dead, not yet reaped by init) counts as gone
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads the process tree from Linux's /proc")
def test_killing_map_jobs_ends_its_worker_processes_too():
    script = (f"import sys, time; sys.path.insert(0, {str(ROOT)!r}); from uarrl.utils import map_jobs; "
              "map_jobs(time.sleep, [120, 120], 2, disable=True)")
    parent, workers = subprocess.Popen([sys.executable, "-c", script]), []
    try:
        deadline = time.monotonic() + 60
        while len(workers := _spawned_workers(parent.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(workers) == 2
        parent.terminate()  # SIGTERM, as `kill PID` sends
        parent.wait(timeout=60)
        deadline = time.monotonic() + 30
        while any(map(_alive, workers)) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(map(_alive, workers)), "the pool's workers outlived their parent"
    finally:
        parent.kill()
        for pid in filter(_alive, workers):
            os.kill(pid, signal.SIGKILL)
