"""vsd_controller."""
