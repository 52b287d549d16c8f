"""Private copy of mwmr_blocks and the WheelController adapter (see fmus.build)."""
