"""Make ``deltaquad.plan`` importable from this checkout.

The shared virtual environment may hold an editable install of another
checkout of deltaquad; put this checkout's ``src/deltaquad`` first on the
package path so that the planner under test is the one next to these tests.
Nothing here needs the compiled extension.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

_SRC = Path(__file__).resolve().parents[2] / "src"
try:
    import deltaquad
except ImportError:  # no installed deltaquad (or its extension missing): use src only
    sys.path.insert(0, str(_SRC))
else:
    _pkg = str(_SRC / "deltaquad")
    if _pkg not in list(deltaquad.__path__):
        deltaquad.__path__.insert(0, _pkg)
