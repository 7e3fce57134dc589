"""Design studies: link parameters of a robot swept over layouts and catches, or optimised.

:mod:`~monkeybar_pin.design.params` names design parameters (``<link>.<field>``) and
applies them through URDF editing; :mod:`~monkeybar_pin.design.sweep` expands a sweep
into cases; :mod:`~monkeybar_pin.design.runner` plans them (serially, on local
processes or on Dask) into a resumable output directory; :mod:`~monkeybar_pin.design.table`
and :mod:`~monkeybar_pin.design.plots` write the results table and its maps;
:mod:`~monkeybar_pin.design.codesign` optimises the parameters jointly with a traverse.
"""
