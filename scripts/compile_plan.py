"""Write ``ssrms_compare/methods/compile_plan.pkl``: what a first run compiles, and in what order.

Usage::

    python scripts/compile_plan.py            # after editing a compiled module
    python scripts/compile_plan.py --check    # exit 1 when the plan is out of date

Compiles every kernel once on an empty, temporary numba cache (about 40 s) and records each
specialisation of a package function, its argument types, the specialisations it calls and its
own compile time (:func:`ssrms_compare.methods.precompile.record_plan`). ``ssrms-compare
compile`` and the pools of ``reproduce`` and ``sweep`` use the plan to compile on all cores;
a plan of other sources is ignored (then they compile on one core, as without a plan), and
``tests/test_precompile.py`` fails until the plan is rewritten.
"""

from __future__ import annotations

import argparse
import os
import pickle
import sys
import tempfile
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when the plan is stale")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="ssrms-numba-") as cache:
        os.environ["NUMBA_CACHE_DIR"] = cache  # before numba is imported: an empty cache
        from ssrms_compare.methods.precompile import PLAN_FILE, load_plan, record_plan

        if args.check:
            ok = load_plan() is not None
            print(f"{PLAN_FILE}: {'up to date' if ok else 'out of date (run this script)'}")
            return 0 if ok else 1
        from ssrms_compare.experiment.warmup import warm_kernels

        plan = record_plan(warm_kernels)
    if not plan.entries:
        print("nothing was compiled: was the cache really empty?", file=sys.stderr)
        return 1
    tmp = PLAN_FILE.with_suffix(".tmp")
    tmp.write_bytes(pickle.dumps(plan, protocol=4))
    tmp.replace(PLAN_FILE)
    seconds = sum(entry.seconds for entry in plan.entries)
    print(
        f"{Path(PLAN_FILE).name}: {len(plan.entries)} specialisations, "
        f"{seconds:.1f} s of compilation, numba {plan.numba_version}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
