"""rerun streaming of simulated runs (live viewers and saved .rrd files) and its blueprint."""
