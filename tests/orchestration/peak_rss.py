"""Run by test_trust.py in a subprocess: ``python -m tests.orchestration.peak_rss ARGS...`` runs ``mwmr ARGS``
in this process and prints its exit code and its own peak RSS (bytes) as JSON on the last line."""

import json
import resource
import sys

from orchestration.cli import main

if __name__ == "__main__":
    code = main(sys.argv[1:])
    print(json.dumps({"exit": code, "peak_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
