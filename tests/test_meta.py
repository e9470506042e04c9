"""Meta-tests: doctests pass; every public callable is documented."""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil

import pytest

import frachybrid

MODULES = sorted(m.name for m in pkgutil.walk_packages(frachybrid.__path__, "frachybrid."))


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0


@pytest.mark.parametrize("name", frachybrid.__all__)
def test_public_names_documented(name):
    obj = getattr(frachybrid, name)
    if inspect.isfunction(obj) or inspect.isclass(obj):
        assert inspect.getdoc(obj), f"{name} has no docstring"


FUNCTIONS = [n for n in frachybrid.__all__ if inspect.isfunction(getattr(frachybrid, n))]
DEFINITIONS = [
    n
    for n in frachybrid.__all__
    if inspect.isfunction(getattr(frachybrid, n))
    or (
        inspect.isclass(getattr(frachybrid, n))
        and not issubclass(getattr(frachybrid, n), (Exception, Warning))
    )
]


def _has_parameters(obj: object) -> bool:
    try:
        return bool(inspect.signature(obj).parameters)  # type: ignore[arg-type]
    except ValueError:
        return False


@pytest.mark.parametrize("name", [n for n in DEFINITIONS if _has_parameters(getattr(frachybrid, n))])
def test_every_public_definition_has_a_numpydoc_parameters_section(name):
    doc = inspect.getdoc(getattr(frachybrid, name)) or ""
    assert "Parameters\n----------" in doc or "Attributes\n----------" in doc, f"{name}: no Parameters"


@pytest.mark.parametrize("name", DEFINITIONS)
def test_every_public_definition_has_a_doctested_example(name):
    """Each public class and function shows itself in a short example (run by test_doctests)."""
    doc = inspect.getdoc(getattr(frachybrid, name)) or ""
    assert ">>> " in doc, f"{name} has no example"


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_parameter_documented(name):
    obj = getattr(frachybrid, name)
    doc = inspect.getdoc(obj) or ""
    for p in inspect.signature(obj).parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        assert p.name in doc, f"{name}: parameter {p.name!r} is not documented"


@pytest.mark.parametrize(
    "call",
    [
        lambda: frachybrid.step(frachybrid.tf("1/(s+1)"), 1.0, 0.1, bogus=1),
        lambda: frachybrid.simulate(frachybrid.Loop("1/(s+1)", frachybrid.clegg()), 1.0, 0.1, bogus=1),
        lambda: frachybrid.margins("1/(s+1)", bogus=1),
    ],
)
def test_unknown_keywords_rejected(call):
    with pytest.raises(TypeError):
        call()


def test_import_loads_no_heavy_module():
    """``import frachybrid`` is light: numba, pyFFTW, scipy.optimize/stats, matplotlib, dask and
    pandas are imported on first use (a guest in the user's process)."""
    import subprocess
    import sys

    heavy = ["numba", "pyfftw", "scipy.optimize", "scipy.stats", "matplotlib", "dask", "pandas"]
    code = f"import sys, frachybrid; print([m for m in {heavy!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_public_names_load_on_first_use():
    """``import frachybrid`` imports no numerics at all (not even numpy: issue 32's "import at most
    2x numpy"); each public name imports its module when first read, ``from frachybrid import X``
    works, ``dir`` lists every name, and an unknown name is an AttributeError."""
    import subprocess
    import sys

    code = (
        "import sys, frachybrid as fh\n"
        "print(sorted(m for m in sys.modules if m.startswith('frachybrid') or m == 'numpy'))\n"
        "from frachybrid import simulate, paper\n"
        "print(simulate.__module__, paper.__name__, set(fh.__all__) <= set(dir(fh)))\n"
        "try:\n"
        "    fh.no_such_name\n"
        "except AttributeError as e:\n"
        "    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == [
        "['frachybrid', 'frachybrid.errors']",
        "frachybrid.hybrid.simulate frachybrid.paper True",
        "module 'frachybrid' has no attribute 'no_such_name'",
    ]


def test_every_lazy_name_is_defined_where_the_table_says():
    import importlib

    import frachybrid as fh

    assert set(fh._LAZY) | {n for n in fh.__all__ if n in vars(fh.errors) or n == "__version__"} == set(
        fh.__all__
    )
    for name, module in fh._LAZY.items():
        loaded = importlib.import_module(module)
        assert getattr(fh, name) is (loaded if module == f"frachybrid.{name}" else getattr(loaded, name))


def test_a_non_model_is_refused_without_importing_python_control():
    """Whether an object is a python-control model needs python-control only when it is already
    imported (it took 1.1 s to say that ``None`` is not a transfer function)."""
    import subprocess
    import sys

    code = (
        "import sys, frachybrid as fh\n"
        "for bad in (None, object(), [1, 2]):\n"
        "    try:\n"
        "        fh.tf(bad)\n"
        "    except fh.ModelError:\n"
        "        pass\n"
        "try:\n"
        "    fh.tf('1/(s+1)') * object()\n"
        "except TypeError:\n"
        "    pass\n"
        "print('control' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_import_computes_no_quadrature():
    """Nothing numeric at import: the describing functions' Gauss-Legendre nodes (an eigen-solve that
    took 1.7 s on a busy machine) are computed on first use."""
    import subprocess
    import sys

    code = (
        "import frachybrid, frachybrid.reset.describing as d; "
        "print(d._gauss.cache_info().currsize); "
        "frachybrid.describing_function(frachybrid.clegg(1.0, 0.5), [1.0]); "
        "print(d._gauss.cache_info().currsize)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == ["0", "1"]
