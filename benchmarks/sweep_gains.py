"""The gain sweep behind tasks/controllers/*.yaml (same rule for all three controllers).

Kept as the documented entry point; the engine is :mod:`compliant_hand.campaigns.sweep`
and the same run is ``compliant-hand sweep``.

Usage: ``python benchmarks/sweep_gains.py [--trials 1] [--workers 2] [--tasks all] [--out out/sweep]``
"""

import sys

from compliant_hand.cli import main

if __name__ == "__main__":
    sys.exit(main(["sweep", *sys.argv[1:]]))
