"""The physiological chain (``cosim calibrate --chain physiological``, the default).

A subject-specific 1-D arterial network calibrated so that its haemodynamics are human; the
paper's chain (``--chain paper``, :mod:`cosim.clinical.algorithms`) is left as it is.
``docs/clinical.md`` describes it. Modules, one job each:

* :mod:`.anatomy`: the 17-vessel network, the measurement sites;
* :mod:`.stiffness`: per-vessel ``beta`` from Olufsen's wave-speed law, one factor per subject;
* :mod:`.inflow`: the aortic-root flow waveform scaled to the cardiac output;
* :mod:`.flows`: regional flow targets from the readings;
* :mod:`.terminals`: the outlets' Windkessels; :mod:`.liver`: the liver at the hepatic artery;
* :mod:`.model`: one solver per subject, parameters changed in place, warm starts;
* :mod:`.parameters`: the parameter set and how it is applied;
* :mod:`.measure`: what the clinic would measure, from a simulated cycle;
* :mod:`.calibrate`: the fit; :mod:`.identifiability`: the fit's covariance, what is identifiable;
* :mod:`.guard`: plausibility; :mod:`.validate`: held-out predictions;
* :mod:`.noise`: measurement noise; :mod:`.synthetic`: the forward-model cohort;
* :mod:`.chain`: one subject through all of it; :mod:`.twin`, :mod:`.report`: the cohort's
  twin results and report.
"""
