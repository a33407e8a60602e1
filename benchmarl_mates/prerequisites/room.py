"""The run folder's room, checked when the experiment is set up, before it trains: BenchMARL
writes the run's checkpoints into its folder (at the end, and every
``experiment.checkpoint_interval``), and a disk without room lost a whole trained run at its
final save, in torch's words. The prerequisite runs' cache checks its own (``cache.py``)."""
from __future__ import annotations

import shutil
from pathlib import Path

from benchmarl.experiment.callback import Callback

from benchmarl_mates.prerequisites.run import checkpoint_bytes


class RunFolderRoom(Callback):
    """``on_setup``: refuses a run whose folder's disk has less free than one checkpoint of
    it needs (``prerequisites.run.checkpoint_bytes``), naming the folder and the fix."""

    def on_setup(self) -> None:
        experiment = self.experiment
        config = experiment.config
        if not (config.checkpoint_at_end or config.checkpoint_interval):
            return
        folder = Path(experiment.folder_name)
        needed, free = checkpoint_bytes(experiment), shutil.disk_usage(folder).free
        if free < needed:
            raise OSError(f"The run folder {folder} has {free / 2**20:,.0f} MiB free, but the run's checkpoint needs "
                          f"about {needed / 2**20:,.0f} MiB: free space there, or set experiment.save_folder to a "
                          "folder with room, before the run trains and cannot be saved.")
