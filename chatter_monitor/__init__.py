"""Online chatter-risk monitor for racing motorcycles (ROS 2 ament_python package)."""

import os

# One BLAS thread unless the user says otherwise: the node's and the tools' linear algebra is
# many small problems (the observed mode's least-squares fits, 6x6 eigenproblems) that threads
# only slow down, most of all on a shared machine; parallel bags run as processes
# (chatter_analyze --jobs). Set before numpy is first imported: every entry point (the node,
# the command-line tools, ``make bench``) imports this package before numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
