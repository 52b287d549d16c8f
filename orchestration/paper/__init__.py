"""The paper's comparison: its Tables 2 and 3 as transcribed, and ``mwmr compare`` (the three controllers side by
side against them)."""
