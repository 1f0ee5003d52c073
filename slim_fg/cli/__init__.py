"""Command-line interface: thin argparse wrappers over the library (``slim-fg ...``)."""
