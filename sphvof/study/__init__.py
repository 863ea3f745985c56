"""Studies: what accuracy costs in time (``sphvof study cost``) and a stability suite of hard
cases (``sphvof study stability``). See docs/studies.md.

- :mod:`.runs`        run specifications, the on-disk run cache and the Dask execution;
- :mod:`.worker`      what one run does in its own process (``python -m sphvof.study.worker``);
- :mod:`.convergence` observed order of convergence and Roache's grid-convergence index;
- :mod:`.cost`        the resolution ladders, the option sweep, the table and the Pareto chart;
- :mod:`.stability`   the hard cases, their pass/fail criteria, the table and the figures;
- :mod:`.commands`    the ``sphvof study`` subcommands (registered by ``sphvof.cli``).
"""
