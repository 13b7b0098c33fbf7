"""File output: CF netCDF writers."""
