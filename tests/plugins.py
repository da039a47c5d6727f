"""A tiny installed distribution for the plug-in tests: modules plus a ``*.dist-info`` whose
``entry_points.txt`` importlib.metadata reads, as ``pip install`` would leave them."""

from __future__ import annotations

import os


def make_distribution(site, name: str, *, modules: dict, entry_points: dict) -> str:
    """Write ``modules`` (file name -> source) and ``NAME-0.1.dist-info`` with ``entry_points``
    (group -> {entry-point name: value}) into the directory ``site``; its path (for ``sys.path``)."""
    site = os.fspath(site)
    os.makedirs(site, exist_ok=True)
    for filename, source in modules.items():
        path = os.path.join(site, filename)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(source)
    info = os.path.join(site, f"{name.replace('-', '_')}-0.1.dist-info")
    os.makedirs(info, exist_ok=True)
    with open(os.path.join(info, "METADATA"), "w", encoding="utf-8") as handle:
        handle.write(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    with open(os.path.join(info, "entry_points.txt"), "w", encoding="utf-8") as handle:
        for group, points in entry_points.items():
            handle.write(f"[{group}]\n" + "".join(f"{key} = {value}\n" for key, value in points.items()) + "\n")
    return site
