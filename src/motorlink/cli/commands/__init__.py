"""The handlers of the ``motorlink`` subcommands, one module per family.

Each handler takes the parsed ``argparse.Namespace`` and returns the text to print:

* :mod:`.design` - ``presets``, ``init``, ``material``, ``elements``, ``modes``, ``check``;
* :mod:`.analyze` - ``analyze`` (the main job);
* :mod:`.mms` - ``mms`` of an oscillator file or of a design;
* :mod:`.numeric` - ``frc``, ``backbone``, ``simulate`` (and :mod:`.torus`, ``frc --quasi-periodic``);
* :mod:`.calibrate` - ``calibrate``;
* :mod:`.study` - ``study``.

A module is imported only when one of its commands runs (:func:`motorlink.cli.entry.main`), so its
library imports sit at its top without slowing down the other commands.
"""

__all__: list[str] = []
