"""Private copy of mwmr_blocks and the FormationMPC adapter (see fmus.build)."""
