"""The SHARP GP2D12 IR proximity sensor as the Maxelbot's OAM reports it (thesis §8.3.2).

The obstacle avoidance module's A/D converter gives a raw reading between 0 and about
550: 0 means nothing in front of the sensor, larger means closer. AP-lite ignores
readings <= 30 (:data:`IGNORE_AT_OR_BELOW`). Fig 8.3 linearises a reading::

    inches = ((6787 / (raw - 3)) - 4) / 2.54

(the bracket is centimetres; dividing by 2.54 gives inches). The sensor's effective
range is 10-80 cm. :func:`distance_to_raw` is the inverse, used by the emulator:
distances are clipped to 10-80 cm and anything beyond 80 cm reads 0. Below 10 cm the
real sensor's output folds back (it reads *farther*); the model saturates at the 10 cm
reading instead, which is the safe direction for obstacle avoidance.

All functions accept scalars or numpy arrays and broadcast.
"""

from __future__ import annotations

import numpy as np

CM_PER_INCH = 2.54
RAW_MAX = 550  # the largest raw reading the OAM reports (object closest; §8.3.3)
ADC_MAX = 1023  # 10-bit A/D: the protocol rejects anything larger
IGNORE_AT_OR_BELOW = 30  # raw readings <= 30 are noise / nothing seen (Fig 8.5 filter)
MIN_CM = 10.0  # effective range of the GP2D12, cm
MAX_CM = 80.0

_A = 6787.0  # Fig 8.3 constants: cm = A / (raw - B) - C
_B = 3.0
_C = 4.0


def valid(raw) -> np.ndarray:
    """True where a raw A/D reading is above the ignore threshold (> 30)."""
    return np.asarray(raw) > IGNORE_AT_OR_BELOW


def raw_to_cm(raw) -> np.ndarray:
    """Distance in cm for raw A/D readings; ``inf`` where the reading is ignored (<= 30).

    ``inf`` means "nothing seen": AP-lite's ``r = RANGE - d`` is then negative and
    clipped to 0, exactly as a missing reading.
    """
    raw = np.asarray(raw, dtype=np.float64)
    ok = raw > IGNORE_AT_OR_BELOW
    safe = np.where(ok, raw, _B + 1.0)  # avoid dividing by zero where the value is unused
    return np.where(ok, _A / (safe - _B) - _C, np.inf)


def raw_to_inches(raw) -> np.ndarray:
    """Fig 8.3, ``ConvertSensorReadingToInches``: inches for raw readings (``inf`` if <= 30)."""
    return raw_to_cm(raw) / CM_PER_INCH


def distance_to_raw(cm) -> np.ndarray:
    """Raw A/D reading (int64) a GP2D12 gives for an object ``cm`` centimetres away.

    Distances are clipped to the sensor's 10-80 cm range (below 10 cm: the 10 cm
    reading, about 487); beyond 80 cm (or ``inf``: no object) the reading is 0.
    Inverse of Fig 8.3: ``raw = 6787 / (cm + 4) + 3``, rounded to the A/D's integer.
    """
    cm = np.asarray(cm, dtype=np.float64)
    near = np.clip(cm, MIN_CM, MAX_CM)
    raw = np.rint(_A / (near + _C) + _B).astype(np.int64)
    return np.where(cm > MAX_CM, 0, raw)


def inches_to_raw(inches) -> np.ndarray:
    """:func:`distance_to_raw` for a distance in inches."""
    return distance_to_raw(np.asarray(inches, dtype=np.float64) * CM_PER_INCH)
