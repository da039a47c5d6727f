"""``peisplan execute``: configurations running for real in the simulated PEIS-Home (thesis 4.9, 5.5,
6.5, Chapter 7).

``scenario`` reads a scenario's world, simulation and events; ``session`` runs the simulation, the
fabric, the devices and the deployment; ``process`` is the top-level process; ``run.execute`` ties
them together and writes the trace. ``fabric`` is the channel layer (in-process here; over Zenoh in
:mod:`peisplan.fabric_zenoh`), ``worldclient`` what functionalities may ask of the world, ``runtime``
and ``functionalities`` the functionality implementations.
"""
