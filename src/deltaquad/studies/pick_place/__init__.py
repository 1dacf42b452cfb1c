"""The pick-and-place mission: its figure (:mod:`.figures`) and the comparison of the two
arms flying it (:mod:`.compare`)."""
