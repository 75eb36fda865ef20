"""The regression snapshots of tests/data, loaded for the tests (how each is made and checked: tests/data/README.md)."""
import json
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"


def load_snapshot(name: str) -> tuple[dict, float]:
    """A snapshot made by tests/data/make_snapshots.py and the tolerance its README justifies.

    Parameters
    ----------
    name : str
        The snapshot's name: the file is ``tests/data/<name>_snapshot.json``.

    Returns
    -------
    tuple of (dict, float)
        The snapshot's values and its tolerance (unit and meaning: the file's ``tolerance_why``).
    """
    doc = json.loads((DATA / f"{name}_snapshot.json").read_text())
    return doc["SNAPSHOT"], doc["tolerance"]


#: the reference mission's plan at a few times (degrees): t_s, arm_a_deg, arm_b_deg
PLAN_SNAPSHOT, PLAN_TOLERANCE_DEG = load_snapshot("plan")
#: the final joint angles (t = tf), Arm-a's 7 and Arm-b's 10 (degrees)
ARM_A_FINAL_DEG = PLAN_SNAPSHOT["arm_a_deg"][PLAN_SNAPSHOT["t_s"].index(60.0)]
ARM_B_FINAL_DEG = PLAN_SNAPSHOT["arm_b_deg"][PLAN_SNAPSHOT["t_s"].index(60.0)]
