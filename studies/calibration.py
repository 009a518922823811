"""Study: the wrist's 10 V no-load joint speeds against thesis 5.7 (the drive calibration).

Run alone: ``python studies/calibration.py --out results`` or ``wristdyn study calibration``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from wristdyn.calibration import no_load_speeds
from wristdyn.study import Report, save_figure


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """Simulate each axis at ±10 V on its pair; compare with the thesis's speeds."""
    import matplotlib.pyplot as plt

    rows = no_load_speeds()
    rep = Report("Wrist no-load joint speeds at 10 V (thesis 5.7)")
    for r in rows:
        rep.add(
            f"no_load_speed_{r.joint}_deg_s",
            r.model_deg_s,
            r.thesis_deg_s,
            f"deg/s; joint pulley {1000 * r.pulley_radius:.2f} mm; error {r.error_percent:+.2f} %",
            label=f"no-load speed {r.joint} [deg/s]",
        )
    rep.paragraph(
        "A joint's steady no-load speed does not depend on its inertia, so the 3.5x slower "
        "Y axis (thesis 5.6 blames 'the much larger moment of inertia' and a 'slight "
        "variance in pulley size') needs a 3.5x larger transmission ratio: the bottom "
        "pulley is calibrated to 3.5x the X/Z pulleys."
    )
    fig, ax = plt.subplots(figsize=(5, 3))
    names = [r.joint for r in rows]
    ax.bar([k - 0.2 for k in range(3)], [r.thesis_deg_s for r in rows], 0.4, label="thesis 5.7")
    ax.bar([k + 0.2 for k in range(3)], [r.model_deg_s for r in rows], 0.4, label="wristdyn")
    ax.set_xticks(range(3), names)
    ax.set_ylabel("no-load speed at 10 V [deg/s]")
    ax.legend()
    save_figure(fig, out / "no_load_speeds.png")
    return rep.write(out)


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
