"""The private numpy / scipy routines: imported by one module only, each checked against the
public function at first use, with the public path taken when the check fails."""

import ast
import functools
from pathlib import Path

import numpy as np
import pytest

import macob
from macob.learning import internals
from macob.learning.internals import eigh

PACKAGE = Path(macob.__file__).parent


def private_reaches(source: str) -> set[str]:
    """The private numpy / scipy names (a dotted part starting with "_") a module imports or
    reaches by attribute (`np.linalg._umath_linalg`, `scipy.optimize._lbfgsb`)."""
    found = set()
    aliases = {"np": "numpy", "numpy": "numpy", "scipy": "scipy"}
    for node in ast.walk(ast.parse(source)):
        names = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names = [f"{node.module}.{alias.name}" for alias in node.names]
        elif isinstance(node, ast.Attribute):
            parts, value = [node.attr], node.value
            while isinstance(value, ast.Attribute):
                parts.insert(0, value.attr)
                value = value.value
            if isinstance(value, ast.Name) and value.id in aliases:
                names = [".".join([aliases[value.id], *parts])]
        for name in names:
            root, *rest = name.split(".")
            if root in ("numpy", "scipy") and any(p.startswith("_") for p in rest):
                found.add(name)
    return found


def test_private_numpy_and_scipy_names_are_reached_from_one_module():
    reaching = {
        str(p.relative_to(PACKAGE)): private_reaches(p.read_text())
        for p in sorted(PACKAGE.rglob("*.py"))
    }
    reaching = {name: names for name, names in reaching.items() if names}
    assert set(reaching) == {"learning/internals.py"}, reaching
    assert reaching["learning/internals.py"] == {
        "numpy.linalg._umath_linalg",
        "scipy.optimize._lbfgsb",
        "scipy.optimize._lbfgsb_py",
    }
    # the walk sees the forms it looks for
    source = (
        "import numpy as np\nimport scipy.linalg._flapack\nfrom scipy.spatial import "
        "_ckdtree\nx = np.core._multiarray.y\nfrom numpy.linalg import eigh\n"
    )
    assert private_reaches(source) == {
        "scipy.linalg._flapack",
        "scipy.spatial._ckdtree",
        "numpy.core._multiarray",
        "numpy.core._multiarray.y",
    }


def test_no_module_of_learning_keeps_a_mutable_global():
    for path in sorted((PACKAGE / "learning").rglob("*.py")):
        tree = ast.parse(path.read_text())
        assert not [n for n in ast.walk(tree) if isinstance(n, ast.Global)], path


@pytest.fixture
def rechecked(monkeypatch):
    """The routines' checks run again in the test and after it (with the real routines)."""
    checks = (internals._checked_eigh_lo, internals.setulb_driver)
    for check in checks:
        check.cache_clear()
    yield monkeypatch
    monkeypatch.undo()
    for check in checks:
        check.cache_clear()


def graded_stacks():
    """Symmetric stacks like LWLR's weighted Gram matrices (graded, rank-deficient) and single
    matrices."""
    rng = np.random.default_rng(14)
    for r, q, rank in ((10, 13, 10), (10, 13, 4), (13, 1, 13), (3, 5, 2), (1, 2, 1)):
        x = rng.normal(size=(q, r, rank)) * np.logspace(0, -6, r)[:, None]
        a = x @ x.transpose(0, 2, 1)
        yield a
        yield a[0]


def assert_numpy_eigh() -> None:
    for stack in graded_stacks():
        ours, public = eigh(stack), np.linalg.eigh(stack)
        assert ours[0].shape == stack.shape[:-1] and ours[1].shape == stack.shape
        np.testing.assert_array_equal(ours[0], public[0])
        np.testing.assert_array_equal(ours[1], public[1])


def test_direct_eigh_equals_numpy_eigh_bit_for_bit():
    """The LAPACK gufunc called directly gives `numpy.linalg.eigh`'s results exactly."""
    assert internals._checked_eigh_lo() is internals._eigh_lo() is not None  # in use here
    assert_numpy_eigh()
    for stack in graded_stacks():
        np.testing.assert_array_equal(eigh(stack, direct=False)[0], np.linalg.eigh(stack)[0])
    with pytest.warns(RuntimeWarning), pytest.raises(np.linalg.LinAlgError):
        eigh(np.full((3, 3), np.nan))


def wrong_eigh(a, signature):
    """Another routine's answer: the eigenvalues moved by one unit in the last place."""
    lam, u = np.linalg.eigh(a)
    return np.nextafter(lam, np.inf), u


def failing_eigh(a, signature):
    raise TypeError("eigh_lo() takes another signature")


@pytest.mark.parametrize("routine", [None, wrong_eigh, failing_eigh])
def test_eigh_takes_numpy_eigh_when_the_private_routine_changed(rechecked, routine):
    rechecked.setattr(internals, "_eigh_lo", lambda: routine)
    assert internals._checked_eigh_lo() is None
    assert_numpy_eigh()


def test_the_private_lbfgsb_driver_evaluates_the_public_points():
    routine = internals._setulb_routine()
    if routine is None:
        pytest.skip("this scipy has no private L-BFGS-B routine")
    assert internals._agrees_with_public(functools.partial(internals._drive_setulb, routine))
    # the check tells a driver that differs (here: fewer corrections kept)
    for fewer in (1, 3):

        def drive(evaluate, x0, lower, upper, maxcor, fewer=fewer):
            return internals._drive_setulb(routine, evaluate, x0, lower, upper, fewer)

        assert not internals._agrees_with_public(drive)


@pytest.mark.parametrize("routine", [None, (lambda *args: 1 / 0, {}, {})])
def test_no_private_lbfgsb_driver_when_the_routine_is_absent_or_fails(rechecked, routine):
    rechecked.setattr(internals, "_setulb_routine", lambda: routine)
    assert internals.setulb_driver() is None
