"""Accumulation planes: where a fiber settles between the walls, found from the drift of its flips.

* `finder`: the map of the flips' drift, its zeros and their refinement (`finder.accumulation_planes`).
* `runs`: one run's spec, budget and result; `sides`: a plane's two sides and their verdict; `results`: the
  planes and the finder's result; `tumbling`: period, amplitude and irregularity of the flips.
* `sweeps`: tables of many fibers (resumable, in parallel); `tables`: their CSV and Markdown forms.
* `shipped`: the tables shipped in ``fibersim/data``; `reference`: the paper's values.
"""
