"""Every public function, method and class of softgrip has a docstring."""
from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil

import softgrip

# Generated code, and the finite-element package (documented on its own).
SKIPPED = ("softgrip.protocol.generated", "softgrip.design.fea")


def _skipped(name: str) -> bool:
    return any(name == s or name.startswith(s + ".") for s in SKIPPED)


# Imports every module of the package tree except the skipped ones, the __main__ entry points (importing one
# runs it) and those whose import needs a module that is not installed.
def _modules() -> list:
    out, todo = [], [(softgrip.__path__, "softgrip.")]
    while todo:
        path, prefix = todo.pop()
        for info in pkgutil.iter_modules(path, prefix):
            if _skipped(info.name) or info.name.rsplit(".", 1)[-1] == "__main__":
                continue
            try:
                module = importlib.import_module(info.name)
            except ModuleNotFoundError as e:
                if (e.name or "").startswith("softgrip"):
                    raise
                continue
            out.append(module)
            if info.ispkg:
                todo.append((module.__path__, info.name + "."))
    return out


# qualname -> whether the def/class statement in the module's source starts with a docstring.
def _documented_in_source(module) -> dict:
    try:
        tree = ast.parse(inspect.getsource(module))
    except (OSError, TypeError):
        return {}
    out = {}

    def walk(body, prefix):
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                key = prefix + node.name      # a property's getter and setter share a name: either documents it
                out[key] = out.get(key, False) or ast.get_docstring(node) is not None
                if isinstance(node, ast.ClassDef):
                    walk(node.body, prefix + node.name + ".")

    walk(tree.body, "")
    return out


# The function behind a class attribute (method, static/class method, property getter), or None.
def _function_of(attr):
    if isinstance(attr, (staticmethod, classmethod)):
        attr = attr.__func__
    if isinstance(attr, property):
        attr = attr.fget
    return attr if inspect.isfunction(attr) else None


def _public_objects():
    seen = set()
    for module in _modules():
        for name, obj in vars(module).items():
            if name.startswith("_") or not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            owner = getattr(obj, "__module__", "") or ""
            if not owner.startswith("softgrip") or _skipped(owner) or "<locals>" in obj.__qualname__:
                continue
            key = (owner, obj.__qualname__)
            if key in seen:
                continue
            seen.add(key)
            yield owner, obj.__qualname__, obj
            if inspect.isclass(obj):
                for attr_name, attr in vars(obj).items():
                    fn = _function_of(attr)
                    if attr_name.startswith("_") or fn is None or not fn.__qualname__.startswith(obj.__qualname__ + "."):
                        continue
                    yield owner, fn.__qualname__, fn


def test_public_functions_and_classes_have_docstrings():
    sources: dict = {}
    missing = []
    count = 0
    for owner, qualname, obj in _public_objects():
        count += 1
        if owner not in sources:
            sources[owner] = _documented_in_source(importlib.import_module(owner))
        documented = sources[owner].get(qualname)
        if documented is None:          # not a plain def/class statement: ask the object
            documented = bool(obj.__doc__ and obj.__doc__.strip())
        if not documented:
            missing.append(f"{owner}.{qualname}")
    assert count > 300, f"the walk found only {count} public objects"
    assert not missing, f"{len(missing)} public functions/classes without a docstring:\n" + "\n".join(sorted(missing))
