"""The names of ``ppnet report``'s scales and parts, importable at once (the CLI's choices).

:mod:`ppnet.bench.experiments.reproduce` holds what each name runs; it checks at import that its parts are
these, in this order.
"""

CLI_SCALES = ("smoke", "cpu", "paper")  # the scales a user picks (reproduce.SCALES holds their sizes)
PART_NAMES = ("table1", "table2", "data", "table3", "table4", "table5", "fig1", "fig4", "fig56", "beyond")  # run order
