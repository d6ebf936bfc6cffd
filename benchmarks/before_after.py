"""Speed figures of whichever cosim is first on the path, for comparing two checkouts on the
same machine one after the other:

    PYTHONPATH=/path/to/old/checkout python benchmarks/before_after.py before cca ibif adan56
    PYTHONPATH=. python benchmarks/before_after.py now cca ibif adan56

Prints ``TAG name: value unit`` lines: the order-1 and order-2 kernels (best of 5) and openBF's
networks to their periodic state (best of 2; adan56 once).
"""

import sys

from benchmarks.solver import ns_per_cell_step, to_periodic_state
from cosim.core import resources


def main(tag: str, cases: list[str]) -> None:
    ns_per_cell_step(150, 2, 10, 1)                  # compile / load first
    for n, order in ((150, 2), (1500, 2), (1500, 1)):
        steps = 20000 if n == 150 else 2000
        print(f"{tag} kinetic_order{order}_{n}_cells: "
              f"{ns_per_cell_step(n, order, steps, 5):.1f} ns/cell-step", flush=True)
    models = resources.scenarios() / "openbf" / "boileau2015"
    for case in cases:
        runs = 1 if case == "adan56" else 2
        wall = min(to_periodic_state(models / case / f"{case}.yaml")[0] for _ in range(runs))
        print(f"{tag} openbf_{case}_to_periodic_state: {wall:.3f} s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
