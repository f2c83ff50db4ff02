"""The task-file reader: the only reader of task files, into the typed :class:`Task`.

``reader`` (:func:`load_task`, :func:`task_from_data`), ``seams`` (the one seam reader, for a
``[seam]`` and every ``[[seam]]``), ``cell`` (the cell keys), ``options`` (the stage option
tables), ``model`` (the :class:`Task` value).
"""

from weldopt.taskfile.model import Task
from weldopt.taskfile.reader import load_task, task_from_data

__all__ = ["Task", "load_task", "task_from_data"]
