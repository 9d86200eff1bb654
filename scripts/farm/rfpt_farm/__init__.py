"""rfpt-farm: renders the frames (or tiles) of one rfpt job on a Ray cluster."""
