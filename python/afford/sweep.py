"""``python -m afford.sweep``: a comparison swept on Ray (see ``afford.ray_sweep``).

The implementation lives in ``afford.ray_sweep`` so that the tasks' functions have a module the
workers import. ``import afford.sweep`` binds ``afford.sweep`` to this module, which is why the
module is callable: ``afford.sweep(config, out, ...)`` is ``afford.ray_sweep.sweep`` either way
(and so is ``afford.sweep.sweep``).
"""

import sys
import types

from .ray_sweep import main, sweep


class _CallableModule(types.ModuleType):
    """This module, called as the function ``sweep``."""

    def __call__(self, *args, **kwargs):
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

if __name__ == "__main__":
    sys.exit(main())
