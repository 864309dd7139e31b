"""The Python implementations that the compiled core replaced, kept as its reference.

Also the NumPy forms of the control step's small-vector arithmetic, which the
scalar forms in ``flyswatter.model.control`` replaced (``control``).
"""
