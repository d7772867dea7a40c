"""Assertions on the numbers each notebook shows: module ``nb<stem>`` has ``check(results: dict)``.

For ``notebooks/01_kinematics.ipynb`` the module is ``nb01_kinematics.py``. `tests/test_notebooks.py`
executes the notebook, collects its ``RESULTS`` dict and passes it to ``check``; a notebook without a
check module fails the suite.
"""
