"""Layer 5, what the user touches: the ``stickslip`` command (:mod:`.cli`) and the
reproduction of the paper (:mod:`.reproduce`)."""
