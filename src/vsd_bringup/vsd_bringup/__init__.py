"""vsd_bringup: the vsd nodes together."""
