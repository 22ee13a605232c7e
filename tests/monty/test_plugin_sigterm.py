"""A second signal (a process group's, passed on by ``rankorder monty`` too) does not cut off the first one's cleanup."""

import signal
import subprocess
import sys
import time

import pytest

CHILD = """
import sys, time
from pathlib import Path
from rankorder.monty import __main__ as m, benchmark

def run(*a, **kw):  # stands in for a benchmark whose cleanup (closing the cluster) takes a while
    Path(sys.argv[1], "running").touch()
    try:
        time.sleep(120)
    finally:
        Path(sys.argv[1], "cleanup-started").touch()
        time.sleep(3)
        Path(sys.argv[1], "cleanup-done").touch()

benchmark.run = run
sys.exit(m.main(["benchmark", "--arms", "stock", "--seeds", "1", "--quick", "--no-progress",
                 "--out", str(Path(sys.argv[1], "out"))]))
"""


@pytest.mark.parametrize("first, code, line", [(signal.SIGTERM, 143, "rankorder: terminated"),
                                               (signal.SIGINT, 130, "rankorder: interrupted")])
def test_a_second_signal_waits_for_the_first_ones_cleanup(first, code, line, tmp_path, child_env):
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path)], stderr=subprocess.PIPE, text=True,
                         env=child_env(RANKORDER_CACHE=str(tmp_path / "cache")))
    try:
        for mark, sig in (("running", first), ("cleanup-started", signal.SIGTERM)):
            for _ in range(1200):
                if (tmp_path / mark).exists():
                    break
                time.sleep(0.05)
            p.send_signal(sig)
        assert p.wait(timeout=60) == code
        assert p.stderr.read().strip().splitlines() == [line]
        assert (tmp_path / "cleanup-done").exists()
    finally:
        p.kill()
