"""The ride report as a page, a face over offline's figures (:mod:`wc_vibration.offline.report`): :mod:`.page`
draws and renders it, :mod:`.live` writes the node's page and its input bag (for ``~/report``, in a worker)."""
