"""The study of the thesis's chapter 6, reproduced and extended: scenarios as data, runs,
and the published findings checked against what a run measures.

Layer 6: may import every layer below it (model to identify) and Pinocchio.

* :mod:`.scenarios` -- the scenarios, their open settings and the sensitivity variants;
* :mod:`.run` -- building and running scenarios, on any ``concurrent.futures.Executor``;
* :mod:`.findings` -- each published finding as data (claim, runs, measure, rule, narrative)
  beside the measured numbers, with one verdict function; :func:`~.findings.all_findings`;
* :mod:`.controllers` -- the chapter-5 controller comparison: rankings and claims;
* :mod:`.extensions` -- the analyses of the study beyond the thesis, and their goals;
* :mod:`.robustness` -- Monte Carlo over parameter error, computed torque against adaptive
  control, in chunks on any executor.
"""
