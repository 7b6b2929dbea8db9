"""Write the example push file of ``drake-push calibrate pushes``
(tests/data/poptart_box_pushes.csv): 24 probe pushes of the poptart box simulated by our
own model with a known calibration (centre offset (4, -3) mm, c = 0.7 x uniform,
mu_c = 0.35) and 0.3 mm / 0.3 deg of noise on the final poses. Not MCube data.

    PYTHONPATH=. python tools/make_example_pushes.py [OUT.csv]
"""

from __future__ import annotations

import sys
from pathlib import Path

from drake_push.core.objects import object_type
from drake_push.mechanics.calibration import save_pushes_csv, synthetic_pushes

#: The known parameters of the example file.
TRUTH = {"offset": (0.004, -0.003), "c_ratio": 0.7, "mu_c": 0.35}


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else
               Path(__file__).resolve().parents[1] / "tests" / "data" / "poptart_box_pushes.csv")
    pushes = synthetic_pushes(object_type("poptart_box").footprint(), 24, **TRUTH,
                              noise_mm=0.3, noise_deg=0.3, seed=7)
    save_pushes_csv(out, pushes)
    print(out)


if __name__ == "__main__":
    main()
