"""How a system runs: the master's loop (:mod:`orchestration.loop.master`), the engines behind it (FMUs through FMPy,
the blocks in process, OSP libcosim, ecos), the FMI instance it drives, the divergence monitor and the progress bar."""
