"""The process-wide kernel that the PyNEST-style functions act on."""

from spikesim.kernel.engine import Kernel

kernel = Kernel()
