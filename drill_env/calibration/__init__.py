"""Calibration layer: the rig model identified from a measured record, with its uncertainty.

* :mod:`~drill_env.calibration.record`: reading CSV and MATLAB records, units, checks;
* :mod:`~drill_env.calibration.cleaning`: glitch and burst rejection, filters, stick detection;
* :mod:`~drill_env.calibration.replay`: the bit side driven by the measured top speed and WOB;
* :mod:`~drill_env.calibration.fit_data`: a record cleaned and filtered for fitting, its windows and blocks;
* :mod:`~drill_env.calibration.laws`: the bit-rock laws compared and the fields each fits;
* :mod:`~drill_env.calibration.rig_model`: the rig's fixed structure, its top assembly, its time step;
* :mod:`~drill_env.calibration.replay_fit`: the replay fit and law selection;
* :mod:`~drill_env.calibration.posterior`: the replay parameters' posterior (emcee);
* :mod:`~drill_env.calibration.closed_loop`: the rig run free, and its drive's fit;
* :mod:`~drill_env.calibration.free_run`: candidate free-running structures and their cross-validation;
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
