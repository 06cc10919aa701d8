"""numpy, pandas and matplotlib when they are installed; None when not.

The client never requires them: without numpy the series are lists, without
pandas there is no DataFrame, without matplotlib no plot.  Looked up once,
at import (the tests block them in a separate process to check the client
without them).
"""


def _find(name):
    try:
        return __import__(name)
    except ImportError:
        return None


numpy = _find("numpy")
pandas = _find("pandas")


def pyplot():
    """matplotlib.pyplot, imported only when a plot is asked for (it is slow
    to import); raises ImportError naming what to install."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError("plotting needs matplotlib (Debian: apt install python3-matplotlib)") from e
    return plt


def require_pandas():
    if pandas is None:
        raise ImportError("DataFrames need pandas (Debian: apt install python3-pandas); "
                          "without it use .series, .grid and .axes")
    return pandas


def array(values):
    """A float array from a JSON list: numpy's when present (null -> nan), else the list."""
    if numpy is None:
        return values
    return numpy.array(values, dtype=float)
