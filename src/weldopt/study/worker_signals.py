"""The embedded cluster's workers leave Ctrl-C to the study's own process.

Ctrl-C in a terminal reaches every process of the foreground group: the ``weldopt study``
client and the worker processes its local cluster spawned. The client handles it (the finished
chunks are kept, the cluster is closed, "interrupted" is printed); a worker would print Dask's
tracebacks of its interrupted event loop. :class:`IgnoreInterrupt`, registered on the embedded
cluster (:func:`weldopt.study.cluster.local_cluster`), makes each worker ignore ``SIGINT``, the
ones its nanny starts again included; the workers of an external cluster are left alone.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["IgnoreInterrupt"]


class IgnoreInterrupt(WorkerPlugin):
    """A worker plugin: ``SIGINT`` ignored in the worker process."""

    name = "weldopt-ignore-sigint"

    def setup(self, worker: Any) -> None:  # noqa: ARG002 - the plugin protocol's argument
        """Ignore ``SIGINT`` from now on (Dask runs this in the worker's main thread)."""
        if threading.current_thread() is threading.main_thread():  # signals: main thread only
            signal.signal(signal.SIGINT, signal.SIG_IGN)
