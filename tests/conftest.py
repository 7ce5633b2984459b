"""Test configuration: non-interactive plotting, single-threaded BLAS for stable timing."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

# Property-based tests draw the same examples on every run (CI and a user's machine give the
# same verdict); HYPOTHESIS_PROFILE=explore draws fresh random examples to hunt for new cases.
from hypothesis import settings as _hyp_settings  # noqa: E402

_hyp_settings.register_profile("fixed", derandomize=True)
_hyp_settings.register_profile("explore", derandomize=False)
_hyp_settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fixed"))
