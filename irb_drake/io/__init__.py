"""The user's edge: case files and parameters validated once, one-line errors, output places, run files."""
