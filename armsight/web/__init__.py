"""The dashboard: a browser page served for a run, a client of the graph like a recorder (see
:mod:`armsight.web.bridge` for how it reaches the graph from the server's thread, :mod:`armsight.web.server`
for the HTTP API)."""
