"""Campaigns: many episodes over a job grid, resumable, summarised.

* :mod:`~compliant_hand.campaigns.grid` — the shared job grid: resume by run key, the
  process-pool executor, one compiled task per worker.
* :mod:`~compliant_hand.campaigns.compare` — tasks × controllers × trials (``compare``,
  ``run``, ``demo``).
* :mod:`~compliant_hand.campaigns.faults` — fault × controller × task × trials (``faults``).
* :mod:`~compliant_hand.campaigns.sweep` — the gain sweep behind the controller configs.
"""
