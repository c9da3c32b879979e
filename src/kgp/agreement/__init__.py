"""Do the collision backends agree? A diagnostic above the checker (it builds checkers of both backends),
never imported by the checker or a backend: ``compare`` classes every configuration the fast and the
pybullet backends answer differently (:func:`~kgp.agreement.compare.compare`); ``cases`` builds hand-made
contact cases at +1 mm, 0 and -1 mm (:func:`~kgp.agreement.cases.contact_cases`). Run by
``tests/agreement`` and ``tools/check_agreement.py``; docs/collision.md has the measurements.
"""

from kgp.agreement.compare import BAND, PYBULLET_MARGIN, Agreement, Difference, compare

__all__ = ["BAND", "PYBULLET_MARGIN", "Agreement", "Difference", "compare"]
