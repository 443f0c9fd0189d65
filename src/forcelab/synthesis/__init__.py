"""Controller synthesis (LMIs with cvxpy) and independent verification."""
