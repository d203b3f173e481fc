"""vsd_sim."""
