"""turnout-twin: a ROS 2 digital twin of an instrumented railway turnout."""
import os as _os

# One BLAS thread per process unless the user chose otherwise. The twin's dense algebra (the
# calibration's trust-region SVDs, the filter's covariance) is medium-sized and runs beside
# other processes (the five graph nodes, a test suite, fleet workers): OpenBLAS threads then
# fight for the cores, and an SVD of the calibration Jacobian measured 10x slower with the
# default threading than with one thread on a loaded 2-core machine (1.28 s vs 0.13 s).
# Has effect only when turnout_twin is imported before numpy (the CLI, the nodes, the benches).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
