"""Imported by every Python process that has bench/probe on PYTHONPATH (site.py): the step-cost
meter of bench/stepcost.py, active only with VSD_STEP_COST_DIR set."""
import os
import sys

if os.environ.get('VSD_STEP_COST_DIR'):
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    import stepcost
    stepcost.install_from_env()
