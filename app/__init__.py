"""The hexarot-tune application layer: the command line (and, later, the HTTP service)."""
