"""How results are shown: figures (PNG) of runs, sweeps, profiles, contacts and benchmarks, their
text tables, the building blocks of the HTML pages, the Markdown of the generated docs pages, VTK
files and 3D renders. Nothing here reads a run folder."""
