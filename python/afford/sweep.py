"""``python -m afford.sweep``: a comparison swept on Ray (see ``afford.ray_sweep``).

The implementation lives in ``afford.ray_sweep`` so that ``afford.sweep`` stays the function
the package exports and the tasks' functions have a module the workers import.
"""

import sys

from .ray_sweep import main

if __name__ == "__main__":
    sys.exit(main())
