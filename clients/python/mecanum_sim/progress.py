"""A sweep job's progress: one line rewritten in a terminal, one output
updated in place in a notebook (never a new line per poll), nothing
elsewhere (logs, pipes)."""
import sys


def _in_notebook():
    if "ipykernel" not in sys.modules:
        return False
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    ip = get_ipython()
    return ip is not None and getattr(ip, "kernel", None) is not None


def _text(info, width=30):
    points, done = info.get("points", 0), info.get("points_done", 0)
    frac = min(max(float(info.get("progress", 0.0)), 0.0), 1.0)
    full = int(round(frac * width))
    return (f"[{'#' * full}{'.' * (width - full)}] {frac * 100:5.1f}%  "
            f"{done}/{points} points  {info.get('elapsed_s', 0):.1f} s  {info.get('status', '')}")


class _Terminal:
    def __init__(self, stream):
        self.stream, self.last = stream, None

    def update(self, info):
        text = _text(info)
        if text != self.last:
            self.stream.write("\r" + text)
            self.stream.flush()
            self.last = text

    def close(self):
        if self.last is not None:
            self.stream.write("\n")
            self.stream.flush()


class _Notebook:
    def __init__(self):
        from IPython.display import Pretty, display
        self.Pretty, self.handle, self.last = Pretty, display(Pretty(""), display_id=True), None

    def update(self, info):
        text = _text(info)
        if text != self.last:
            self.handle.update(self.Pretty(text))
            self.last = text

    def close(self):
        pass


class _Callback:
    def __init__(self, fn):
        self.fn = fn

    def update(self, info):
        self.fn(info)

    def close(self):
        pass


class _Silent:
    def update(self, info):
        pass

    def close(self):
        pass


def progress_for(progress):
    """progress: True (auto: notebook, terminal, or silent), False, or a
    callable given each job status dict (status, progress, points,
    points_done, elapsed_s)."""
    if callable(progress):
        return _Callback(progress)
    if not progress:
        return _Silent()
    if _in_notebook():
        return _Notebook()
    if sys.stderr.isatty():
        return _Terminal(sys.stderr)
    return _Silent()
