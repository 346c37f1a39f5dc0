"""Calibration layer: the rig model identified from a measured record, with its uncertainty.

* :mod:`~drill_env.calibration.record`: reading CSV and MATLAB records, units, checks;
* :mod:`~drill_env.calibration.cleaning`: glitch and burst rejection, filters, stick detection;
* :mod:`~drill_env.calibration.replay`: the bit side driven by the measured top speed and WOB;
* :mod:`~drill_env.calibration.fit`: replay fit, law selection, posterior (emcee), closed loop;
* :mod:`~drill_env.calibration.metrics`: the per-window measures and their targets;
* :mod:`~drill_env.calibration.calibrate`: the ``calibrate`` and ``validate`` workflows.

Sits on the physics layer; knows nothing of Gymnasium or Stable-Baselines3.
"""

from drill_env.calibration.calibrate import CalibrationResult, calibrate, read_samples, validate
from drill_env.calibration.record import Record, RecordError, load_record, shipped_record_path

__all__ = [
    "CalibrationResult",
    "Record",
    "RecordError",
    "calibrate",
    "load_record",
    "read_samples",
    "shipped_record_path",
    "validate",
]
