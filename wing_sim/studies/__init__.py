"""Studies: many independent runs of the model (sweeps, flutter maps, Monte Carlo) on dask.distributed.

`specs` builds the list of run specs (plain dicts, every input of a run fixed before submission),
`runs` holds the task functions (one spec in, one plain record out), `runner` executes a list of
specs serially, on an embedded LocalCluster or on an existing dask scheduler, and `table` writes
the records with their inputs to CSV and Parquet.
"""
