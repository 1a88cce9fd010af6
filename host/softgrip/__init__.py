"""softgrip: firmware and host toolkit for pneumatic soft grippers."""
import os

# The toolkit parallelises by processes (diagnosis fits, FE sweeps); its dense linear algebra is small, so BLAS
# threads would only spin against those processes. Set before numpy loads; a caller's own setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
del _var

__version__ = "0.2.0"
