"""What a run leaves: its status, its record (streamed to ``results.csv``), its metrics, the summary it prints, its
figures, and the folder that holds them (claimed, locked, written atomically, read back)."""
