"""Private copy of mwmr_blocks and the MecanumPlant adapter (see fmus.build)."""
