"""The clinical pipeline: the paper's Algorithms 1-3 over a cohort (``docs/clinical.md``).

cohort.py       cohort files: format, loading, range checks
synthetic.py    the bundled synthetic cohort (generator)
waveforms.py    velocity cycles from Doppler readings (PS, ED, HR, VTI)
simulate.py     simulate_network: the one entry to the 1-D solver
algorithms.py   Algorithms 1-3 as printed (with the reading notes applied)
estimator.py    an identifiable estimate of beta (transit time / distal waveform)
liver.py        the liver FMU under P_a(t) (Algorithm 3)
subject_run.py  one subject through the pipeline (picklable, for pools and Dask)
runner.py       the cohort: local process pool or Dask, resumable result files
report.py       parameters.csv, validation.csv, report.md and figures
twin.py         twin experiment: known parameters -> synthetic measurements -> estimates
ssp.py          SSP 1.0 export of a subject's calibrated liver
"""
