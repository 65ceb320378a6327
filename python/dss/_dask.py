"""The Dask side of :func:`dss.campaign` (imported only when a campaign is given a client):
the worker plugin that installs a campaign's description and records on every worker once."""

from __future__ import annotations

from typing import Any

from distributed import WorkerPlugin

# The dict itself (the package's name `campaign` is the function, not the module).
from .campaign import _worker_specs


class SpecPlugin(WorkerPlugin):
    """Installs one campaign (its :class:`dss.campaign._Spec`) in a worker process: the
    scheduler keeps the plugin and gives it to every worker, those that join later too."""

    def __init__(self, spec: Any):
        self.spec = spec

    def setup(self, worker: Any) -> None:
        _worker_specs[self.spec.token] = self.spec

    def teardown(self, worker: Any) -> None:
        _worker_specs.pop(self.spec.token, None)


def install(client: Any, spec: Any) -> str:
    """Register the campaign's plugin on ``client``'s cluster; returns its name."""
    name = f"dss-campaign-{spec.token}"
    client.register_plugin(SpecPlugin(spec), name=name)
    return name


def uninstall(client: Any, name: str) -> None:
    """Remove the plugin (the workers forget the campaign); a cluster that went away is no
    error."""
    try:
        client.unregister_worker_plugin(name)
    except Exception:  # noqa: BLE001, S110
        pass
