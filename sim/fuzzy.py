"""The fuzzy rule base of Table 5 and its Sugeno inference, vectorised over any array shape.

Inputs E and DE are normalised to [-1, 1] and covered by seven triangular sets NB, NM, NS, Z, PS,
PM, PB centred at -1, -2/3, …, 1 (neighbouring sets cross at membership ½, so the memberships of
one input sum to 1). The output has seven singletons at the same centres. The weighted average of
the rule outputs (product inference) is then a bilinear interpolation of the rule table between
the two active sets of each input, which is how it is computed here.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SET_NAMES", "CENTRES", "RULES", "infer"]

SET_NAMES = ("NB", "NM", "NS", "Z", "PS", "PM", "PB")
CENTRES = np.linspace(-1.0, 1.0, 7)
CENTRES.flags.writeable = False

_TABLE_5 = """
      NB  NM  NS  Z   PS  PM  PB
  NB  NB  NB  NB  NB  NM  NS  Z
  NM  NB  NB  NB  NM  NS  Z   PS
  NS  NB  NB  NM  NS  Z   PS  PM
  Z   NB  NM  NS  Z   PS  PM  PB
  PS  NM  NS  Z   PS  PM  PB  PB
  PM  NS  Z   PS  PM  PB  PB  PB
  PB  Z   PS  PM  PB  PB  PB  PB
"""


def _parse_rules(table: str) -> np.ndarray:
    rows = [line.split() for line in table.strip().splitlines()[1:]]
    return np.array([[SET_NAMES.index(name) for name in row[1:]] for row in rows], dtype=np.int64)


RULES = _parse_rules(_TABLE_5)
"""(7, 7) output set index of each rule: RULES[i_DE, i_E] (rows DE, columns E, as Table 5 prints it)."""
RULES.flags.writeable = False


def _locate(x: np.ndarray):
    """Lower active set index j (0…5) and the weight of the upper set j+1, for x in [-1, 1]."""
    position = (x + 1.0) * 3.0
    j = np.clip(np.floor(position), 0, 5).astype(np.int64)
    return j, position - j


def infer(E: np.ndarray, DE: np.ndarray) -> np.ndarray:
    """Normalised control action DU of Table 5's rules (the DU of Eq. 15) from E (Eq. 16) and DE (Eq. 17).

    E, DE: same shape, values in [-1, 1] -> DU, same shape, in [-1, 1].
    """
    i, ti = _locate(np.asarray(E, dtype=float))
    j, tj = _locate(np.asarray(DE, dtype=float))
    out = CENTRES[RULES]
    return (1.0 - ti) * ((1.0 - tj) * out[j, i] + tj * out[j + 1, i]) + ti * (
        (1.0 - tj) * out[j, i + 1] + tj * out[j + 1, i + 1]
    )
