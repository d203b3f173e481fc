"""vsd_bag."""
