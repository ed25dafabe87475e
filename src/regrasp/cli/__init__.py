"""Thin command-line entry points; each subcommand module has add_parser() and run()."""
