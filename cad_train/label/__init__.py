"""cad-label: the CAD annotation app (a local web page) and what it edits."""
