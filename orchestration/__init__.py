"""The co-simulation master (FMPy), scenarios, results, reports and the ``mwmr`` command line."""
