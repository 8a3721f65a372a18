"""Namespaces whose names are imported on first use, so that a command's
``--help`` loads no Drake: the package's and :mod:`gree_drake.simulation`'s."""
import importlib


def lazy_namespace(package: str, exports: dict):
    """``(__getattr__, __dir__)`` for the ``__init__`` of ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : dict
        Each public name and the submodule it comes from (relative to ``package``).

    Returns
    -------
    (callable, callable)
        A module ``__getattr__`` that imports a name (or a submodule) on first use
        (an unknown one is an ``AttributeError``), and a module ``__dir__``.
    """
    namespace = importlib.import_module(package).__dict__

    def getattr_(name):
        if name in exports:
            value = getattr(importlib.import_module(f".{exports[name]}", package), name)
            namespace[name] = value
            return value
        try:
            return importlib.import_module(f".{name}", package)     # a submodule
        except ModuleNotFoundError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None

    def dir_():
        return sorted(set(namespace) | set(exports))

    return getattr_, dir_
