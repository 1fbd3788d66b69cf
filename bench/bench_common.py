"""What every benchmark script shares: the machine's load and writing its figures."""

import json
import os
import pathlib
import signal
import subprocess


def loadavg() -> list[float]:
    """The 1, 5 and 15 minute load averages, rounded (every figure carries the load)."""
    return [round(v, 2) for v in os.getloadavg()]


def report(res: dict, print_result, out: str | None) -> dict:
    """Print ``res`` with ``print_result`` and write it as JSON to ``out`` (if given)."""
    print_result(res)
    if out:
        with open(out, 'w', encoding='utf-8') as f:
            json.dump(res, f, indent=2)
    return res


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far [s] (NaN once it is gone)."""
    try:
        fields = pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return float('nan')
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def stop_process(proc: subprocess.Popen, timeout: float = 15.0) -> int | None:
    """SIGINT (a node's clean stop), SIGKILL after ``timeout``; the exit status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode
