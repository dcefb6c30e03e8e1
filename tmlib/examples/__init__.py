"""The thesis' own programs, in Python, installed with the library.

``block_stacking``: Figure 5-5's enhanced block stacking (``python -m
tmlib.examples.block_stacking [port]``). They are part of the package so that a
notebook can import them on any install, a grading image included.
"""
