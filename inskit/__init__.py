"""inskit: from a raw MEMS IMU log to a trustworthy Kalman-filter error model.

Conventions (the same everywhere in the package):

* **Units** are SI inside: s, Hz, rad, rad/s, m/s^2, deg C. Every name that carries a unit says it
  (``tau_s``, ``sample_rate_hz``, ``gyro_rad_s``, ``arw_rad_per_sqrt_s``). Readers convert on the way
  in; reports and tables convert on the way out (:mod:`inskit.units`).
* **Frames**: the body frame is the sensor's own x, y, z axes as printed on the part.
* **Quaternions** are Hamilton, scalar first ``[w, x, y, z]``, rotating body to reference.
* **Noise densities** are one-sided, as datasheets and Kalibr quote them: white rate noise of
  density N [rad/s/sqrt(Hz)] has Allan deviation N / sqrt(tau).
"""

from __future__ import annotations

__version__ = "0.1.0"
