"""``fxtsym campaign``: many flights of a scenario and its controller variants, on Dask, measured.

* :mod:`.spec`     the campaign spec (TOML), validated (file, key, rule)
* :mod:`.samples`  the samples: each flight's inputs from (seed, index), the initial state
* :mod:`.variants` each variant's scenario file and generated controller, and the bundle of files
  a worker needs
* :mod:`.flight`   one flight on a worker (the task function :func:`fly`)
* :mod:`.runner`   Dask: a LocalCluster or an existing scheduler, the progress bar, killed workers, Ctrl-C
* :mod:`.store`    crash-safe part files, then one Parquet (CSV) table
* :mod:`.report`   report.md and its figures
* :mod:`.run`      :func:`run_campaign`, what the command does

Dask, pyarrow and tqdm come with the ``campaign`` extra (``pip install 'fxtsym[campaign]'``); they
are imported only when a campaign runs.
"""
