"""Analysis tools: ATF, closed-loop linearization, TM-600 analyses (numpy/scipy only)."""
