"""Looking at what the runs wrote: a video of a run from its log (:mod:`rhex.viewing.video`, ``rhex video``)
and one self-contained HTML page of any output folder (:mod:`rhex.viewing.report`, ``rhex report``).

This layer reads the folders the experiments write (``run.json``, the log, JSON results, PNG figures) and
sits above them: it may import the experiments (for the thesis's numbers they cite), never the command line.
The runs' folders themselves are read by :mod:`rhex.viewing.run_folder`.
"""
