"""The benchmarks' sizes and categories, in a module of their own so that the command line can show
them as defaults without loading the benchmarks."""

CLUTTER = ("none", "medium", "high")

SIGMAS = (1, 2, 3, 4)

SCENES_PER_CATEGORY = 10

N_SCENES = 100

SIZES = (4, 6, 8, 10, 12)

SCENES = 400

QUICK_SCENES = 12

#: Object counts of ``bench components`` (the issue's 1,000 to 10,000 independent objects).
COMPONENT_SIZES = (1000, 2000, 5000, 10000)
