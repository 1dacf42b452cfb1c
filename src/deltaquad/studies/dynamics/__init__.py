"""Dynamics validation: the arm on a fixed test stand in MuJoCo (:mod:`.stand`), the
analytic models against it (:mod:`.validation`) and the figures of docs/dynamics.md
(:mod:`.report`)."""
