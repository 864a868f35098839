"""Every public name has a docstring (python-control's habit)."""

import importlib
import inspect
import pkgutil

import semidamp

MODULES = [m.name for m in pkgutil.walk_packages(semidamp.__path__, "semidamp.")]


def public_members():
    for modname in MODULES:
        mod = importlib.import_module(modname)
        assert mod.__doc__, f"module {modname} has no docstring"
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{modname}.{name}", obj


def test_every_public_function_and_class_is_documented():
    missing = [n for n, obj in public_members() if not (obj.__doc__ or "").strip()]
    assert not missing, missing


def test_public_methods_of_public_classes_are_documented():
    missing = []
    for n, obj in public_members():
        if inspect.isclass(obj) and obj.__module__.startswith("semidamp"):
            for mname, meth in vars(obj).items():
                if mname.startswith("_") or not callable(meth):
                    continue
                doc = inspect.getdoc(getattr(obj, mname))
                if not doc:
                    missing.append(f"{n}.{mname}")
    assert not missing, missing
