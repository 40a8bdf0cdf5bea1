"""Reference solutions of the course's exercises, one module per notebook (``nb01`` for
``notebooks/01_environment``). Each function has the name and signature of the exercise's stub.

This is the instructor's part of the repository: the student release
(``python scripts/notebooks.py release DIR``) does not include it and ``ultra_lite`` never
imports it. The hidden tests (:mod:`instructor.hidden`) grade against these functions;
``python -m instructor record`` writes the visible checks' expected values for their fixed inputs
(``ultra_lite/exercises/expected/``); ``python scripts/notebooks.py sync`` writes them into the
solution copies in ``instructor/notebooks/``."""
