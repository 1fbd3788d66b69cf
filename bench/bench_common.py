"""What every benchmark script shares: the machine's load and writing its figures."""

import json
import os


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
