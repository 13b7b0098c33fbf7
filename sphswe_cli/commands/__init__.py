"""The commands of ``sphswe``, imported one family at a time by :mod:`sphswe_cli.cli`."""
