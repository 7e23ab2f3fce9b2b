"""The type stubs (spacearm/_spacearm.pyi) describe exactly the extension's public API."""

from __future__ import annotations

import ast
from pathlib import Path

import spacearm
import spacearm._spacearm as ext

STUB = Path(spacearm.__file__).with_name("_spacearm.pyi")


def stub_classes():
    tree = ast.parse(STUB.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            names = set()
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    names.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    names.add(item.target.id)
            out[node.name] = {n for n in names if not n.startswith("_") or n == "__len__"}
    return out


def test_stub_classes_match_the_extension():
    stubs = stub_classes()
    runtime = {name for name in dir(ext) if isinstance(getattr(ext, name), type)}
    assert set(stubs) == runtime
    for cls, names in stubs.items():
        if issubclass(getattr(ext, cls), BaseException):
            continue
        public = {n for n in dir(getattr(ext, cls)) if not n.startswith("_")}
        if "__len__" in names:
            public.add("__len__")
        assert names == public, f"{cls}: stub-only {sorted(names - public)}, runtime-only {sorted(public - names)}"


def test_every_public_method_has_a_docstring():
    for cls in (ext.Robot, ext.Payload, ext.Ellipsoid, ext.FreeFlying):
        for name in dir(cls):
            if not name.startswith("_"):
                assert getattr(cls, name).__doc__, f"{cls.__name__}.{name} has no docstring"


def test_package_marks_itself_typed():
    assert STUB.with_name("py.typed").exists()
