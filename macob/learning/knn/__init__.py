"""The exact k-NN engine of the sensorimotor and interest models (spec 3.2).

    KnnIndex                      the interface: add, add_many, query, points (a Protocol)
    GrowingIndex(dim)             the engine: deduplicated points, k-d trees or a scan, exact
    BruteIndex(dim)               the definition, searched in full: the tests' reference
    IndexSnapshot                 a read-only view of a GrowingIndex's stored points
    Neighbourhood                 a frozen local copy around a centre, on a snapshot
    nearest_earlier(points, start)  the nearest earlier point of every point, in one batch
    distances_to(diff)            the one fixed distance formula every answer uses
    distances_of(points, rows, queries)  that formula for rows of candidates (compiled)

Every answer is ordered by (distance, insertion index) and its distances come from the fixed
formula on the stored float64 coordinates, so it depends only on the points added, in order.
"""

from macob.learning.knn.distance import distances_to
from macob.learning.knn.earlier import nearest_earlier
from macob.learning.knn.index import GrowingIndex
from macob.learning.knn.nearest import distances_of
from macob.learning.knn.neighbourhood import Neighbourhood
from macob.learning.knn.protocol import KnnIndex
from macob.learning.knn.reference import BruteIndex
from macob.learning.knn.snapshot import IndexSnapshot

__all__ = [
    "BruteIndex",
    "GrowingIndex",
    "IndexSnapshot",
    "KnnIndex",
    "Neighbourhood",
    "distances_of",
    "distances_to",
    "nearest_earlier",
]
