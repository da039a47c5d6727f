"""``peisplan execute``: configurations running for real in the simulated PEIS-Home (thesis 4.9, 5.5,
6.5, Chapter 7).

``scenario`` reads a scenario's world, simulation and events; ``session`` runs the simulation, the
fabric, the devices and the deployment; ``process`` is the top-level process; ``run.execute`` ties
them together and writes the trace. The channel layer is a fabric of :mod:`peisplan.fabrics`
(in-process by default; the distributed run is :mod:`peisplan.distributed`), ``worldclient`` what
functionalities may ask of the world, ``runtime`` what a running functionality is,
``functionalities`` the built-in implementations and ``implementations`` the registry of them all
(built-ins and plug-ins).
"""
