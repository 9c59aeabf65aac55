"""The study: the runs of section 4 and of random rooms, their metrics, the claims, the report and its figures.

``design`` says which runs, ``runs`` makes them (in the worker processes of ``pool``), ``metrics``/``grid``/
``episodes`` tell how a run went, ``claims``/``accounts`` check the paper against them, ``report``/``plots``
write ``docs/results.md`` and its figures, ``reproduce`` does all of it (``vnav reproduce``); ``sweep``,
``rooms``, ``roomstudy``, ``roomreport`` and ``tune`` go beyond the paper's three rooms.  Nothing is imported
here: ``vnav run`` pays only for what it uses.
"""
