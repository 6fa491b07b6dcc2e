"""Mutant names for ``scripts/mutation``: every mutant of an area, or a seeded random sample.

The full set (about 7000 mutants over the four areas) takes days on a shared 2-core machine;
a uniform sample of ``N`` per area gives the score with a binomial confidence interval.
Reads mutmut's ``mutants/**/*.py.meta`` (run ``mutmut run`` once to generate them).

Usage: ``python tests/mutation_sample.py names AREA [N] [SEED]`` prints one name per line;
``python tests/mutation_sample.py score AREA [N] [SEED]`` the score of those already run
(killed and timed out over all checked, mutmut's own definition) with a 95 % Wilson
interval, and the survivors.
"""

from __future__ import annotations

import json
import math
import random
import sys
from pathlib import Path

AREAS = {"mechanics": "fictload.mechanics.", "fictitious": "fictload.robot.fictitious.",
         "feasibility": "fictload.planning.feasibility.", "solvers": "fictload.solvers."}
"""Area -> prefix of its mutants' names."""


def names(area: str, mutants: Path = Path("mutants")) -> list[str]:
    """Every generated mutant of ``area``, sorted."""
    prefix = AREAS[area]
    found = []
    for meta in sorted(mutants.rglob("*.py.meta")):
        found += [k for k in json.loads(meta.read_text())["exit_code_by_key"]
                  if k.startswith(prefix)]
    return sorted(found)


def chosen(area: str, count: int | None = None, seed: int = 23) -> list[str]:
    """The area's mutants, or a seeded uniform sample of ``count`` of them, sorted."""
    every = names(area)
    if count is None or count >= len(every):
        return every
    return sorted(random.Random(seed).sample(every, count))


def exit_codes(mutants: Path = Path("mutants")) -> dict[str, int | None]:
    """mutmut's recorded exit code of every mutant (None: not run yet)."""
    out: dict[str, int | None] = {}
    for meta in mutants.rglob("*.py.meta"):
        out.update(json.loads(meta.read_text())["exit_code_by_key"])
    return out


def wilson(killed: int, total: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion [0..1]."""
    if total == 0:
        return 0.0, 1.0
    p = killed / total
    centre = (p + z * z / (2 * total)) / (1 + z * z / total)
    half = z * math.sqrt(p * (1 - p) / total + z * z / (4 * total * total)) / (1 + z * z / total)
    return centre - half, centre + half


def main(argv: list[str]) -> int:
    if len(argv) < 2 or argv[0] not in ("names", "score") or argv[1] not in AREAS:
        print(f"usage: mutation_sample.py names|score {{{','.join(AREAS)}}} [N] [SEED]",
              file=sys.stderr)
        return 2
    picked = chosen(argv[1], int(argv[2]) if len(argv) > 2 else None,
                    int(argv[3]) if len(argv) > 3 else 23)
    if argv[0] == "names":
        print("\n".join(picked))
        return 0
    codes = exit_codes()
    checked = [n for n in picked if codes.get(n) is not None]
    killed = [n for n in checked if codes[n] in (1, 3, 36, -24, 24, 152, 255)]
    low, high = wilson(len(killed), len(checked))
    print(f"{argv[1]}: {len(killed)}/{len(checked)} killed = "
          f"{100 * len(killed) / max(1, len(checked)):.1f} % (95 % interval {100 * low:.0f}-"
          f"{100 * high:.0f} %; {len(picked) - len(checked)} of the {len(picked)} not run yet)")
    for name in checked:
        if name not in killed:
            print(f"  survived ({codes[name]}): {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
