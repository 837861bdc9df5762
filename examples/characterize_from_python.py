"""The library path behind `inskit characterize`, stage by stage, on the bundled real MPU6050 log.

    python examples/characterize_from_python.py [LOG]
"""

from __future__ import annotations

import sys

import inskit
from inskit.io import bundled_log_path
from inskit.units import arw_to_deg_per_sqrt_h, rate_to_deg_per_h

path = sys.argv[1] if len(sys.argv) > 1 else bundled_log_path()
log = inskit.load(path)
print(f"{log.samples} samples at {log.sample_rate_hz:g} Hz; time base: {log.quality.policy}")

# one call for all three gyro axes; the segments keep real gaps out of the Allan sums
curves = inskit.allan_deviation(log.gyro_rad_s, log.sample_rate_hz, segments=log.segments)
for i, axis in enumerate("xyz"):
    curve = curves.channel(i)
    regions = inskit.find_regions(curve)
    graphical = inskit.graphical_terms(curve, "gyro", regions)
    fit = inskit.fit_terms(curve, "gyro")
    model = inskit.model_from_terms(graphical, fit, curve, "gyro")
    check = inskit.check_model(model, curve)
    n = graphical.white
    b = graphical.bias_instability
    print(f"gyro_{axis}: N = {arw_to_deg_per_sqrt_h(n.value):.3f} deg/sqrt(h)"
          + (f", B = {rate_to_deg_per_h(b.value):.1f} deg/h at tau1 = {b.tau_s:.3g} s" if b.value else
             f", B: {b.reason}")
          + f"; model worst ratio {check.worst_ratio:.2f}")

# or everything at once, as the CLI does
char = inskit.characterize(log)
inskit.write_report(char, "report.json")
inskit.plot_characterization(char, "adev.png")
print("wrote report.json and adev.png")
