"""The instructor's part of the course, outside the installed package: the reference solutions,
the solution copies of the notebooks, the hidden tests and the grading command.

    python -m instructor record                  # the visible checks' expected values (fixed inputs)
    python -m instructor grade SUBMISSIONS [--out grades.csv] [--seed N]   # the hidden tests -> a table

Nothing here is imported by ``ultra_lite``; the student release (``python scripts/notebooks.py
release DIR``) leaves this folder out.
"""
