"""The measurement scripts, their shared helpers (common.py, client.py, hpp_reference.py)
and their results (results/). Each script runs from the repository root as a module:

    .venv/bin/python -m benchmarks.<script> [options]

(benchmarks/README.md lists them), so that they import each other and the library of this
clone by name, with no ``sys.path`` set by hand.
"""
