"""The package: imports, help() is useful (docstrings on every class, function, method,
property and argument), and the .pyi stub is in step with the module."""
import ast
import inspect
import pathlib
import pydoc
import re

import sdfdisplace as sd

STUB = pathlib.Path(sd.__file__).with_name("__init__.pyi")


def public_members(cls):
    """Names defined by the class itself or its sdfdisplace bases (not object's)."""
    names = set()
    for klass in cls.__mro__:
        if klass is object or klass.__module__ == "builtins":
            continue
        names |= {n for n in vars(klass) if not n.startswith("_")}
    return names


def signature_params(doc):
    """Parameter names from the signature line pybind11 puts first in a docstring."""
    first = doc.strip().splitlines()[0]
    inner = first[first.index("(") + 1: first.rindex(")")]
    return [n for n in re.findall(r"(?:^|, )(\w+):", inner) if n != "self"]


def callables():
    for name in sd.__all__:
        obj = getattr(sd, name)
        if inspect.isclass(obj):
            for member in vars(obj):
                if member.startswith("_") and member != "__init__":
                    continue
                attr = inspect.getattr_static(obj, member)
                if isinstance(attr, property):
                    continue
                func = getattr(obj, member)
                # pybind11 functions start their docstring with their signature; that skips
                # class attributes and the "No constructor defined" __init__ of Light and Image.
                if callable(func) and (func.__doc__ or "").startswith(member + "("):
                    yield f"{name}.{member}", func
        elif callable(obj):
            yield name, obj


def test_import_and_version():
    assert sd.__version__.count(".") == 2
    assert sd.Scene.__module__ == "sdfdisplace"


def test_help_is_useful():
    text = pydoc.render_doc(sd, renderer=pydoc.plaintext)
    for name in sd.__all__:
        assert name in text
    render_help = pydoc.render_doc(sd.render, renderer=pydoc.plaintext)
    for word in ("scene", "settings", "displacement", "progress", "Cancelled", "GIL"):
        assert word in render_help


def test_every_public_object_is_documented():
    for name in sd.__all__:
        obj = getattr(sd, name)
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
        if inspect.isclass(obj):
            for member in public_members(obj):
                attr = inspect.getattr_static(obj, member)
                if isinstance(attr, property):
                    doc = attr.__doc__
                elif callable(getattr(obj, member)):
                    doc = getattr(obj, member).__doc__
                else:
                    continue  # a plain class attribute (Displacement.ops), described in the class docstring
                assert doc and doc.strip(), f"{name}.{member} has no docstring"


def test_every_argument_is_documented():
    for qualname, func in callables():
        doc = func.__doc__
        params = signature_params(doc)
        body = "\n".join(doc.strip().splitlines()[1:])
        for p in params:
            assert re.search(rf"\b{p}\b", body), f"{qualname}: argument {p!r} is not described"


def stub_tree():
    tree = ast.parse(STUB.read_text())
    classes, functions = {}, {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = {}
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members[item.name] = [a.arg for a in item.args.args + item.args.kwonlyargs if a.arg != "self"]
                elif isinstance(item, ast.AnnAssign):
                    members[item.target.id] = None
            classes[node.name] = members
        elif isinstance(node, ast.FunctionDef):
            functions[node.name] = [a.arg for a in node.args.args]
    return classes, functions


def test_stub_is_in_step():
    classes, functions = stub_tree()
    exported_classes = {n for n in sd.__all__ if inspect.isclass(getattr(sd, n))}
    assert set(classes) == exported_classes
    assert set(functions) == set(sd.__all__) - exported_classes
    for name in exported_classes:
        cls = getattr(sd, name)
        own = {n for n in vars(cls) if not n.startswith("_")}
        stub_members = {n for n in classes[name] if not n.startswith("_")}
        assert stub_members == own, f"{name}: stub {sorted(stub_members ^ own)} differ"
    for qualname, func in callables():
        cls_name, _, member = qualname.partition(".")
        stub_params = classes[cls_name][member] if member else functions[cls_name]
        assert stub_params == signature_params(func.__doc__), qualname
