"""``rankorder monty`` from the main environment: a missing Monty environment is one line, exit 2."""

import os
import subprocess
import sys
from pathlib import Path


def _run(*args, **env):
    return subprocess.run([sys.executable, "-m", "rankorder", *args], capture_output=True, text=True,
                          env={**os.environ, **env}, timeout=120)


def test_missing_monty_environment_names_make_monty(tmp_path):
    r = _run("monty", "benchmark", "--objects", "mug,duck", "--out", str(tmp_path / "out"),
             RANKORDER_MONTY_PYTHON=str(tmp_path / "no-such-python"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rankorder: error:") and "make monty" in lines[0]
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_arguments_reach_the_monty_interpreter(tmp_path):
    # a stand-in interpreter that records its argv: everything after `monty` is passed through unchanged
    fake = tmp_path / "python"
    fake.write_text(f"#!/bin/sh\necho \"$@\" > {tmp_path / 'argv'}\nexit 3\n")
    fake.chmod(0o755)
    r = _run("monty", "benchmark", "--arms", "stock,rankorder", "--quick", RANKORDER_MONTY_PYTHON=str(fake))
    assert r.returncode == 3
    assert (tmp_path / "argv").read_text().split() == ["-m", "rankorder.monty", "benchmark", "--arms",
                                                      "stock,rankorder", "--quick"]


def _sigterm(tmp_path, script: str):
    """SIGTERM to ``rankorder monty benchmark`` once its stand-in interpreter (``script``, a shell body that writes
    its pid to ``tmp_path/pid``) has started: (exit code, stderr lines, the stand-in's pid)."""
    import signal
    import time

    fake = tmp_path / "python"
    fake.write_text("#!/bin/sh\n" + script)
    fake.chmod(0o755)
    p = subprocess.Popen([sys.executable, "-m", "rankorder", "monty", "benchmark"], stderr=subprocess.PIPE, text=True,
                         env={**os.environ, "RANKORDER_MONTY_PYTHON": str(fake)})
    try:
        for _ in range(600):
            if (tmp_path / "pid").is_file() and (tmp_path / "pid").read_text().strip():
                break
            time.sleep(0.1)
        p.send_signal(signal.SIGTERM)
        code = p.wait(timeout=90)
        return code, p.stderr.read().strip().splitlines(), int((tmp_path / "pid").read_text())
    finally:
        p.kill()


def test_sigterm_stops_the_monty_interpreter_too(tmp_path):
    import time

    code, lines, child = _sigterm(tmp_path, f"echo $$ > {tmp_path / 'pid'}\nexec sleep 300\n")
    assert code == 143 and lines == ["rankorder: terminated"]
    time.sleep(0.5)
    stat = Path(f"/proc/{child}/stat")
    assert not stat.exists() or stat.read_text().split()[2] == "Z"  # gone (or a zombie waiting to be reaped)


def test_max_memory_reaches_the_monty_interpreter(tmp_path):
    fake = tmp_path / "python"
    fake.write_text(f"#!/bin/sh\necho \"$RANKORDER_MAX_MEMORY\" > {tmp_path / 'limit'}\n")
    fake.chmod(0o755)
    env = {k: v for k, v in os.environ.items() if k != "RANKORDER_MAX_MEMORY"}
    r = subprocess.run([sys.executable, "-m", "rankorder", "--max-memory", "3G", "monty", "benchmark"],
                       capture_output=True, text=True, env={**env, "RANKORDER_MONTY_PYTHON": str(fake)}, timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "limit").read_text().strip() == str(3 * 2**30)


def test_a_stopped_monty_interpreter_s_own_line_is_the_only_one(tmp_path):
    """rankorder.monty prints "rankorder: terminated" and exits 143 itself: the wrapper adds no second line."""
    code, lines, _ = _sigterm(tmp_path, "trap 'kill $!; echo \"rankorder: terminated\" >&2; exit 143' TERM\n"
                                        f"echo $$ > {tmp_path / 'pid'}\nsleep 300 &\nwait\n")
    assert code == 143 and lines == ["rankorder: terminated"]
