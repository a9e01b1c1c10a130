"""Command-line entry points: ``milligym-train`` (``train.py``) and ``milligym-evaluate``
(``evaluate.py``), installed as console scripts; the scripts at the top of a clone call
the same functions."""
