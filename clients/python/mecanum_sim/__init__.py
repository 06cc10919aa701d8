"""mecanum-sim's Python client: the simulation API from notebooks and scripts.

    from mecanum_sim import Client
    c = Client("http://localhost:8080")
    run = c.simulate(torques={"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]}, t_end=4)
    run["x"], run.units["x"]          # numpy arrays when numpy is installed, else lists
    run.to_dataframe()                # with pandas

Only the standard library is required.  The API is described in the
repository's docs/api.md; this package in docs/client.md.
"""
from .client import Client, Job
from .errors import ApiError, JobFailed, MecanumError, RequestTimeout, RetryBudgetExceeded, TransportError
from .results import Comparison, Divergence, Run, SweepResult

__version__ = "0.1.0"
__all__ = ["Client", "Job", "Run", "Comparison", "Divergence", "SweepResult", "MecanumError", "ApiError",
           "RetryBudgetExceeded", "JobFailed", "RequestTimeout", "TransportError"]
