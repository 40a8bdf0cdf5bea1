"""Reference solutions of the course's exercises, one module per notebook (``nb01`` for
``notebooks/01_environment``). Each function has the name and signature of the exercise's stub;
the checks in :mod:`ultra_lite.exercises` grade against them, and
``python scripts/notebooks.py sync`` writes them into the solution copies in
``notebooks/solutions/``. Students: try first, look here after."""
