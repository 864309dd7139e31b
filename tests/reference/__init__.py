"""The Python implementations that the compiled core replaced, kept as its reference."""
