"""Built-in plugins, one package per pipeline stage: every algorithm of a stage is found in
the folder named for it (``plugins/contours/``, ``plugins/visibility/``, ...).  Each module
registers its algorithms through ``stylekit_register_algorithms``, exactly as a
third-party plugin does."""
