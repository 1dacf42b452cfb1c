"""The 3-D shelf pick: planned with and without the shelf term (:mod:`.plan`, drawn by
:mod:`.figures`, written by :mod:`.experiment`) and flown in the simulator (:mod:`.flight`)."""
