"""The seed paper's identification experiments, posture study and seat design, with their reports
(prose, literature verdicts, the calibrated config's writer). The scripts beside this folder run
them (``python experiments/calibrate_seat.py`` and so on); ``jaxseat reproduce --with-fits`` runs
``fits.reproduce_fits``. Only public ``jaxseat`` names are imported here."""
