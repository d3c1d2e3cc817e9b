"""A controller defined outside dgrasp: the paper's intercept controller, made to watch longer before it plans.

Select it by import path (with this folder on PYTHONPATH, or the package installed):

    dgrasp evaluate experiments/linear.yaml --set controller.type=dgrasp_patient:PatientIntercept

or, once installed (`pip install -e examples/patient_controller`), by the name its entry point registers:

    dgrasp evaluate experiments/linear.yaml --set controller.type=patient
"""

from __future__ import annotations

from dgrasp.controllers import InterceptController


class PatientIntercept(InterceptController):
    """InterceptController that may not start planning before `WATCH_S` seconds of sim time (the ramp phase
    holds it parked, observing, until then)."""

    WATCH_S = 1.0  # s of sim time, from the first observation

    def __init__(self, spec):
        super().__init__(spec)
        self.start_at = max(self.start_at, self.WATCH_S)
