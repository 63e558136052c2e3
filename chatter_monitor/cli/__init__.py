"""Command-line tools of chatter_monitor."""

import os

# One BLAS thread unless the user says otherwise: the tools' linear algebra is many small
# problems (the observed mode's least-squares fits, 6x6 eigenproblems) that threads only
# slow down on a shared machine; parallel bags run as processes (chatter_analyze --jobs).
# Set before numpy is first imported (the tools' modules import it after this package).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
