"""The documentation: the built site, its links, the CLI reference, the README."""
