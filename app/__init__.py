"""The hexarot-tune application layer: the HTTP service (`app.api`) and the command line (`app.cli`).

The service imports nothing of the command line; the command line's client commands speak the
service's JSON over HTTP and import nothing of `app.api`.
"""
