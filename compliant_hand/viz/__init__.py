"""Visualisation: result figures (matplotlib) and the meshcat viewer (the ``viz`` extra).

* :mod:`~compliant_hand.viz.colors`: fixed colormaps and gain / force scales (numpy only).
* :mod:`~compliant_hand.viz.meshes`: meshcat geometry of MuJoCo geoms, arrows, materials.
* :mod:`~compliant_hand.viz.html`: offline meshcat window, standalone HTML page, legends.
* :mod:`~compliant_hand.viz.server`: the meshcat web/ZMQ bridge bound to 127.0.0.1, in its
  own process that ends with the command.
* :mod:`~compliant_hand.viz.viewer`: :class:`~compliant_hand.viz.viewer.HandViewer`, the
  live / offline mirror of a task (an episode observer).
* :mod:`~compliant_hand.viz.replay`: animations and HTML exports of an episode log.
* :mod:`~compliant_hand.viz.figures`, :mod:`~compliant_hand.viz.gains_plot`: PNG figures.
"""
