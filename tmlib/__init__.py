"""tmlib: kinematics, serial control and drawing for the Microbot Teachmover.

The course library of "Modern Mechanical Automata" (the thesis the notebooks
follow). ``import tmlib`` stays light: SymPy, meshcat, ipywidgets, pyserial and
scikit-fuzzy load only in the modules that use them, and ``tmlib.Teachmover``
imports the serial client on first use.

>>> import tmlib
>>> tmlib.cart_cmd([5, 0, 0, -90, 0, 0])
array([   0, -522, 1159,  384,  384, 1159])
"""

from .kinematics import Unreachable, cart_cmd, cart_disp

__all__ = ["Unreachable", "cart_cmd", "cart_disp", "Teachmover"]
__version__ = "0.1.0"


def __getattr__(name):
    # The serial client pulls in pyserial: load it only when it is asked for.
    if name == "Teachmover":
        from .client import Teachmover

        return Teachmover
    raise AttributeError(f"module 'tmlib' has no attribute {name!r}")
