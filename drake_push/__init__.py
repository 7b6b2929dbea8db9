"""drake-push: physics-based manipulation planning in clutter, on Drake.

After M. Dogar, *Physics-Based Manipulation Planning in Cluttered Human
Environments* (CMU, 2013). The package is in layers, each importing only from
those below it (enforced by ``make test``): 1 ``core`` (foundations), 2 ``plant``
(the robot and world in a MultibodyPlant), 3 ``mechanics``, ``capture``,
``planning``, ``estimation`` (pure computation: no Drake systems), 4
``scenario``, ``systems``, ``station`` (diagrams), 5 ``viz``, ``runner``,
``validation``, ``demos``, ``bench``, ``cli`` (application).
"""

from pathlib import Path

__version__ = "0.1.0"

#: Root of the ``drake_push`` model package (holds ``package.xml``).
MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
#: Scenario files shipped with the project.
DIAGRAMS_DIR = Path(__file__).resolve().parent.parent / "diagrams"
