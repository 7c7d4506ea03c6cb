"""Reference values for hwb's paired statistics (src/stats.rs), computed once with SciPy.

Run: python scipy_reference.py > scipy_reference.json (numpy and scipy from PyPI; the versions
used are written into the output). The Wilcoxon cases are exact p-values (n <= 50, with ties
and zeros) and normal approximations (n > 50); the bootstrap cases are percentile intervals of
the mean from scipy.stats.bootstrap with many resamples, which hwb's seeded bootstrap (another
generator) must match within Monte Carlo error.
"""
import json

import numpy as np
import scipy
from scipy import stats

rng = np.random.default_rng(20261218)
cases = []
for n, shift, rounding in [(5, 0.5, None), (12, 0.3, None), (24, 0.2, 1), (30, -0.4, None),
                           (50, 0.1, 1), (60, 0.3, None), (72, 0.0, 1), (200, 0.15, 2)]:
    d = rng.normal(shift, 1.0, n)
    if rounding is not None:
        d = np.round(d, rounding)
    r = stats.wilcoxon(d)
    cases.append({"d": d.tolist(), "statistic": float(r.statistic), "p_value": float(r.pvalue)})

boot = []
for n, scale in [(24, 1.0), (48, 3.0)]:
    x = rng.gamma(2.0, scale, n) - 2.0 * scale
    r = stats.bootstrap((x,), np.mean, n_resamples=200000, confidence_level=0.95,
                        method="percentile", random_state=rng)
    boot.append({"x": x.tolist(), "lo": float(r.confidence_interval.low),
                 "hi": float(r.confidence_interval.high), "n_resamples": 200000})

print(json.dumps({"numpy": np.__version__, "scipy": scipy.__version__,
                  "wilcoxon": cases, "bootstrap_percentile_95": boot}, indent=1))
