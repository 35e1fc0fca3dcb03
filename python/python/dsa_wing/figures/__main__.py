"""``python -m dsa_wing.figures --out DIR [--only NAME ...] [--quick] [--scenario FILE]``."""

from __future__ import annotations

import argparse
import sys
import time

from . import FIGURES, write_all


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m dsa_wing.figures",
        description="Regenerate the paper's simulation figures as PNG.",
    )
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--only", nargs="+", choices=sorted(FIGURES), help="figures to write")
    p.add_argument("--quick", action="store_true", help="coarse grids (seconds, not minutes)")
    p.add_argument("--scenario", help="base scenario TOML of Figs. 3A-D (default robot if omitted)")
    a = p.parse_args(argv)
    for name in a.only or list(FIGURES):
        t0 = time.perf_counter()
        (path,) = write_all(a.out, only=[name], quick=a.quick, scenario=a.scenario)
        print(f"{path}  ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
