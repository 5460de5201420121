import os
import tempfile

import matplotlib

matplotlib.use("Agg")

# compiled integrators go to a private cache for the test session, not the user's ~/.cache
os.environ.setdefault("LSPUMP_CACHE_DIR", tempfile.mkdtemp(prefix="lspump-test-cache-"))
