"""``python -m dsa_wing.figures --out DIR [--only NAME[,NAME...] ...] [--quick] [--scenario FILE]``."""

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
    p.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        help=f"figures to write, space or comma separated: {', '.join(FIGURES)}",
    )
    p.add_argument("--quick", action="store_true", help="coarse grids (seconds, not minutes)")
    p.add_argument("--scenario", help="base scenario TOML of Figs. 3A-D (default robot if omitted)")
    a = p.parse_args(argv)
    names = [n for part in (a.only or []) for n in part.split(",") if n] or list(FIGURES)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        p.error(f"--only: unknown figure(s) {', '.join(unknown)}; choose from {', '.join(FIGURES)}")
    total = time.perf_counter()
    for name in names:
        t0 = time.perf_counter()
        (path,) = write_all(a.out, only=[name], quick=a.quick, scenario=a.scenario)
        print(f"{path}  ({time.perf_counter() - t0:.1f} s)")
    print(f"{len(names)} figure(s) in {time.perf_counter() - total:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
