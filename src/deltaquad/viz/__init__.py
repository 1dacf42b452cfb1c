"""Looking at runs: the 3D replay page (:mod:`.replay`), the Foxglove MCAP export
(:mod:`.mcap_export`) and animations (:mod:`.animate`), all fed by the body poses of
:mod:`.poses`. See docs/visualisation.md."""
