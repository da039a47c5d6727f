"""Live distributed execution (issue 7): one process per device, the world in a server, real failures.

Written against :class:`peisplan.fabrics.base.NetworkFabric` only, so any registered fabric whose
devices run in processes of their own carries it (``--fabric zenoh``: :mod:`peisplan.fabrics.zenoh`).
``protocol`` is what the parties say to each other; ``agent`` runs one device's functionalities,
``worldserver`` the simulated world, ``worldclient`` is the world as the others see it; ``agents``,
``deployment`` and ``session`` are the configurator's side; ``spawn`` starts the processes on
loopback, ``run`` ties a run together, ``cli`` is ``peisplan agent`` and ``peisplan world-server``.
"""
