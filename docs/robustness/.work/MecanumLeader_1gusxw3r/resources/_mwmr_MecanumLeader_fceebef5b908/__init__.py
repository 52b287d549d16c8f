"""Private copy of mwmr_blocks and the MecanumLeader adapter (see fmus.build)."""
